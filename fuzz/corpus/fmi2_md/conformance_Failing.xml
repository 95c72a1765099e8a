<?xml version="1.0" encoding="UTF-8"?>
<!-- A clock that ends the simulation (mode 1), discards a step (2) or fails (3) at fail_time. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Failing"
  guid="{c0a1e2d3-0002-4d1c-9a11-a11765e50002}"
  description="y = time; the step that reaches fail_time requests termination, is discarded or fails"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Failing"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="fail_time" valueReference="0" causality="parameter" variability="fixed" description="The step that reaches this time fails"><Real start="0.5" unit="s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" description="The time the last step reached"><Real unit="s"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="mode" valueReference="0" causality="parameter" variability="fixed" description="1: request termination, 2: discard, 3: error"><Integer start="1" min="1" max="3"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="steps" valueReference="1" causality="output" variability="discrete" description="Completed steps"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
