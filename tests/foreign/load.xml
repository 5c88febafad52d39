<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Load" guid="{5a8c1d65-ef45-49fc-9470-ef1d0fc90bca}"
    description="Damped inertia taking torques in N.m and mN.m and a temperature in degC, written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="load" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="mN.m"><BaseUnit kg="1" m="2" s="-2" factor="0.001"/></Unit>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="calls refused with fmi2Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="torque" valueReference="0" causality="input" variability="continuous" description="driving torque">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="torque_mNm" valueReference="1" causality="input" variability="continuous" description="further driving torque, in mN.m">
      <Real start="0" unit="mN.m"/>
    </ScalarVariable>
    <ScalarVariable name="temperature" valueReference="2" causality="input" variability="continuous" description="ambient temperature">
      <Real start="20" unit="degC"/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="3" causality="output" variability="continuous" initial="exact" description="angular velocity of the inertia">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="temperature_K" valueReference="4" causality="output" variability="continuous" initial="calculated" description="ambient temperature in kelvin">
      <Real unit="K"/>
    </ScalarVariable>
    <ScalarVariable name="J" valueReference="5" causality="parameter" variability="tunable" description="moment of inertia">
      <Real start="0.01" unit="kg.m2" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="6" causality="parameter" variability="tunable" description="viscous damping rate">
      <Real start="1" unit="1/s" min="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies="3"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
