<?xml version="1.0" encoding="UTF-8"?>
<!-- Test fixture: ends of other base types than Real (Integer, Boolean, String), for the binding rules. -->
<fmiModelDescription fmiVersion="2.0" modelName="Switch" guid="{00000000-0000-0000-0000-000000000002}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Switch" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="count" valueReference="0" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="count_in" valueReference="1" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="2" causality="output" variability="discrete" initial="calculated">
      <String/>
    </ScalarVariable>
    <ScalarVariable name="label_in" valueReference="3" causality="input" variability="discrete">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="4" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="limit" valueReference="5" causality="parameter" variability="constant" initial="exact">
      <Integer start="3"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
