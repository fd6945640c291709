<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="LoudC"
  guid="{6a1f4e2c-8b3d-4c7e-9f05-2d8e1b7a3c64}"
  description="Logs an error and returns fmi2OK, or logs at every step; a misbehaving C FMU for the uams-cosim tests"
  author="uams-cosim tests"
  version="1.0"
  generationTool="hand-written C (tests/misbehaving)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="LoudC"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="errors (logged with fmi2OK returned)"/>
    <Category name="logStatusWarning" description="a message at every step when chatter > 0"/>
    <Category name="logStatusDiscard" description="status kinds that are not available"/>
    <Category name="logCalls" description="trace of the life-cycle calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"
                    description="input">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
                    description="y = u">
      <Real/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="error_in" valueReference="2" causality="parameter" variability="fixed"
                    initial="exact" description="call that logs an error with fmi2OK: 1 exit initialisation, 2 do step, 3 get y, 4 set u, 0 none">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="switch_at" valueReference="3" causality="parameter" variability="fixed"
                    initial="exact" description="time from which the error is logged">
      <Real unit="s" start="0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="chatter" valueReference="4" causality="parameter" variability="fixed"
                    initial="exact" description="characters of the warning logged at every step (0: none)">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
