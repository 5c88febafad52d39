<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Stopper" guid="{fdc95d6d-f760-4128-aee5-7642aaa36bea}"
    description="Integrator that asks the master to stop at stop_at (fmi2Discard + fmi2Terminated), written in C (test FMU)"
    generationTool="singletrack tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="stopper" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="stop_at reached"/>
    <Category name="logStatusError" description="calls refused with fmi2Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="rate of x">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact" description="integral of u">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="t" valueReference="2" causality="output" variability="continuous" initial="exact" description="the FMU's own time (stop_at once stopped)">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="stop_at" valueReference="3" causality="parameter" variability="tunable" description="time at which the FMU asks the master to stop">
      <Real start="0.35" unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
