<?xml version="1.0" encoding="UTF-8"?>
<!-- A nonlinear oscillator; FMU states cannot be saved. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="VanDerPol"
  guid="{c0a1e2d3-0006-4d1c-9a11-a11765e50006}"
  description="The Van der Pol oscillator, classical Runge-Kutta"
  generationTool="dipc-fmu conformance set (tests/conformance)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="VanDerPol"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <LogCategories>
    <Category name="logEvents" description="Model events"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x0" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="2"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="x1" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="mu" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="substeps" valueReference="0" causality="parameter" variability="fixed"><Integer start="4" min="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
