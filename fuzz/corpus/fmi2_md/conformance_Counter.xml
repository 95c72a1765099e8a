<?xml version="1.0" encoding="UTF-8"?>
<!-- An Integer that ticks at fixed times; a fixed communication step. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Counter"
  guid="{c0a1e2d3-0003-4d1c-9a11-a11765e50003}"
  description="count steps up by one at t = k * period"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Counter"
    canHandleVariableCommunicationStepSize="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logEvents" description="Ticks"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="period" valueReference="0" causality="parameter" variability="fixed"><Real start="0.25"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="since" valueReference="1" causality="output" variability="continuous" description="Time since the last tick"><Real/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="count" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
