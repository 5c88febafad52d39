<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Counter3" instantiationToken="{6013f6b4-256d-4add-9cfd-ad92946945ac}"
    description="Integrator and step counter that asks the master to stop at stop_at (terminateSimulation), written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="counter3" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUState="false" canSerializeFMUState="false" hasEventMode="false"
      providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="stop_at reached"/>
    <Category name="logStatusError" description="calls refused with fmi3Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="0" unit="1" description="rate of x (times sign)"/>
    <Float64 name="x" valueReference="2" causality="output" variability="continuous" initial="exact" start="0" unit="1" description="integral of sign * u while hold is false"/>
    <Int32 name="steps" valueReference="3" causality="output" variability="discrete" initial="exact" start="0" description="number of doSteps done"/>
    <Boolean name="positive" valueReference="4" causality="output" variability="discrete" initial="exact" start="false" description="x is greater than 0"/>
    <String name="label" valueReference="5" causality="parameter" variability="fixed" description="a label">
      <Start value="counter"/>
    </String>
    <String name="label_out" valueReference="6" causality="output" variability="discrete" initial="calculated" description="label followed by /3"/>
    <Int32 name="sign" valueReference="7" causality="input" variability="discrete" start="1" description="factor of u"/>
    <Boolean name="hold" valueReference="8" causality="input" variability="discrete" start="false" description="true: x does not change"/>
    <Float64 name="stop_at" valueReference="9" causality="parameter" variability="tunable" start="0.35" unit="s" description="time at which the FMU asks the master to stop"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <InitialUnknown valueReference="6" dependencies="5"/>
  </ModelStructure>
</fmiModelDescription>
