<?xml version="1.0" encoding="UTF-8"?>
<!-- A stiff linear ODE. The DefaultExperiment has no stepSize. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="StiffDecay"
  guid="{c0a1e2d3-0005-4d1c-9a11-a11765e50005}"
  description="x1' = -k_fast (x1 - x2), x2' = -k_slow x2, backward Euler"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="StiffDecay"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x1" valueReference="0" causality="output" variability="continuous" initial="exact" description="Fast state"><Real start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="x2" valueReference="1" causality="output" variability="continuous" initial="exact" description="Slow state"><Real start="1"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="k_fast" valueReference="2" causality="parameter" variability="fixed"><Real start="1000" unit="1/s"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="k_slow" valueReference="3" causality="parameter" variability="fixed"><Real start="1" unit="1/s"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="substeps" valueReference="0" causality="parameter" variability="fixed" description="Backward-Euler steps per communication step"><Integer start="2" min="1"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="tolerance" valueReference="4" causality="output" variability="discrete" description="The tolerance of fmi2SetupExperiment, 0 when none was defined"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
