<?xml version="1.0" encoding="UTF-8"?>
<!-- Variable names that are not identifiers, as modelling tools export them. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="OddNames"
  guid="{c0a1e2d3-0008-4d1c-9a11-a11765e50008}"
  description="A first-order lag with names such as der(x), u.in[1] and a name with a space"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="OddNames"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.05"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="u.in[1]" valueReference="0" causality="input" variability="continuous"><Real start="1"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="x" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="y.out[2]" valueReference="3" causality="output" variability="continuous"><Real/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="gain k" valueReference="4" causality="parameter" variability="tunable"><Real start="2"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="T" valueReference="5" causality="parameter" variability="fixed"><Real start="0.5"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="steps" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="1 2"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2 5 6"/>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="7" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
