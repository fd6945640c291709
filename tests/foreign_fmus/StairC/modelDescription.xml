<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="StairC"
  guid="{b4d07c35-62e1-4f9a-a8c3-15e9f27d40b6}"
  description="A counter, +1 every second, that ends the simulation at stop_at (fmi2DoStep returns fmi2Discard, fmi2Terminated); a plain C FMU for the uams-cosim tests"
  author="uams-cosim tests"
  version="1.0"
  generationTool="hand-written C (tests/foreign_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="StairC"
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
    <Category name="logStatusError" description="refused calls (always logged)"/>
    <Category name="logStatusDiscard" description="the end of the simulation at stop_at; status kinds that are not available"/>
    <Category name="logCalls" description="trace of the life-cycle calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete"
                    initial="exact" description="1 at the start, +1 at every whole second after it">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="stop_at" valueReference="1" causality="parameter" variability="fixed"
                    initial="exact" description="time at which the FMU ends the simulation">
      <Real unit="s" start="8.8"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>

</fmiModelDescription>
