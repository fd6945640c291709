<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FirstOrderLagC"
  guid="{5a1d3c2e-7f40-4b8e-9c61-0e2f4a7b9d13}"
  description="First-order lag y' = (u - y)/T, exact zero-order-hold step; a plain C FMU for the uams-cosim tests"
  author="uams-cosim tests"
  version="1.0"
  generationTool="hand-written C (tests/c_fmu)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="FirstOrderLagC"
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
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="refused calls (always logged)"/>
    <Category name="logStatusDiscard" description="status kinds that are not available"/>
    <Category name="logCalls" description="trace of the life-cycle calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="0.001"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"
                    description="input of the lag">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous"
                    initial="calculated" description="output of the lag, y0 at the start">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T" valueReference="2" causality="parameter" variability="fixed"
                    initial="exact" description="time constant, finite and &gt; 0">
      <Real unit="s" start="0.02"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="y0" valueReference="3" causality="parameter" variability="fixed"
                    initial="exact" description="initial output">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="4"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
