<?xml version="1.0" encoding="UTF-8"?>
<!-- Reads resources/table.txt through fmuResourceLocation. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="ResourceTable"
  guid="{c0a1e2d3-0007-4d1c-9a11-a11765e50007}"
  description="y(t) interpolated in the table resources/table.txt"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="ResourceTable"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2.5" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="y" valueReference="0" causality="output" variability="continuous"><Real/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="rows" valueReference="0" causality="output" variability="discrete" description="Rows read from the file"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
