<?xml version="1.0" encoding="UTF-8"?>
<!-- Test fixture: an instrument whose ends use units other than the plant's (deg, degC, K, and deg_down: degrees from the hanging position). -->
<fmiModelDescription fmiVersion="2.0" modelName="Gauge" guid="{00000000-0000-0000-0000-000000000001}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Gauge" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
    <Unit name="degC">
      <BaseUnit K="1" offset="273.15"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
    </Unit>
    <Unit name="deg_down">
      <!-- degrees from the hanging position (pi rad): upright (0 rad) is -180 -->
      <BaseUnit rad="1" factor="0.017453292519943295" offset="3.141592653589793"/>
    </Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="angle" valueReference="0" causality="output" variability="continuous" initial="calculated">
      <Real unit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="setpoint" valueReference="1" causality="input" variability="continuous">
      <Real unit="deg" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="temp_c" valueReference="2" causality="output" variability="continuous" initial="calculated">
      <Real unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="temp_k" valueReference="3" causality="input" variability="continuous">
      <Real unit="K" start="300"/>
    </ScalarVariable>
    <ScalarVariable name="tilt_down" valueReference="4" causality="input" variability="continuous">
      <Real unit="deg_down" start="-180"/>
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
