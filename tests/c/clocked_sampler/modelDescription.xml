<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ClockedSampler"
  description="Sample and hold at the ticks of a periodic input clock"
  generationTool="subjugator-fmi tests" instantiationToken="{5b1e3c52-6f0a-4d7e-9a51-3c2a8c1d0f42}">
  <CoSimulation modelIdentifier="ClockedSampler" canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize="0.01" hasEventMode="true"/>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0" description="the signal sampled"/>
    <Clock name="sample" valueReference="1001" causality="input" intervalVariability="constant"
      intervalDecimal="0.5" description="the sampling clock, every 0.5 s from t = 0"/>
    <Float64 name="y" valueReference="2" causality="output" variability="discrete" clocks="1001"
      initial="calculated" description="u at the latest tick"/>
    <Int32 name="samples" valueReference="3" causality="output" variability="discrete" clocks="1001"
      initial="calculated" description="the ticks so far"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1 1001"/>
    <Output valueReference="3" dependencies="1001"/>
  </ModelStructure>
</fmiModelDescription>
