// not_provided3.cpp: the FMI 3.0 functions a co-simulation FMU of ours does not provide
// (model exchange, scheduled execution, the other number types, binaries, clock
// fractions, intervals set by the host, derivatives, configuration mode): each logs
// that it is not supported and returns fmi3Error.  Their signatures are those of
// fmi3FunctionTypes.h, parameter names left out.
#include "fmi3_call.hpp"

using namespace pyfmi;

PYFMI_EXPORT fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Float32[], size_t) {
    return not_provided3(instance, "fmi3GetFloat32");
}

PYFMI_EXPORT fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int8[], size_t) {
    return not_provided3(instance, "fmi3GetInt8");
}

PYFMI_EXPORT fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt8[], size_t) {
    return not_provided3(instance, "fmi3GetUInt8");
}

PYFMI_EXPORT fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int16[], size_t) {
    return not_provided3(instance, "fmi3GetInt16");
}

PYFMI_EXPORT fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt16[], size_t) {
    return not_provided3(instance, "fmi3GetUInt16");
}

PYFMI_EXPORT fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt32[], size_t) {
    return not_provided3(instance, "fmi3GetUInt32");
}

PYFMI_EXPORT fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int64[], size_t) {
    return not_provided3(instance, "fmi3GetInt64");
}

PYFMI_EXPORT fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[], size_t) {
    return not_provided3(instance, "fmi3GetUInt64");
}

PYFMI_EXPORT fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference[], size_t, size_t[], fmi3Binary[], size_t) {
    return not_provided3(instance, "fmi3GetBinary");
}

PYFMI_EXPORT fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float32[], size_t) {
    return not_provided3(instance, "fmi3SetFloat32");
}

PYFMI_EXPORT fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int8[], size_t) {
    return not_provided3(instance, "fmi3SetInt8");
}

PYFMI_EXPORT fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt8[], size_t) {
    return not_provided3(instance, "fmi3SetUInt8");
}

PYFMI_EXPORT fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int16[], size_t) {
    return not_provided3(instance, "fmi3SetInt16");
}

PYFMI_EXPORT fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt16[], size_t) {
    return not_provided3(instance, "fmi3SetUInt16");
}

PYFMI_EXPORT fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt32[], size_t) {
    return not_provided3(instance, "fmi3SetUInt32");
}

PYFMI_EXPORT fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int64[], size_t) {
    return not_provided3(instance, "fmi3SetInt64");
}

PYFMI_EXPORT fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[], size_t) {
    return not_provided3(instance, "fmi3SetUInt64");
}

PYFMI_EXPORT fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference[], size_t, const size_t[], const fmi3Binary[], size_t) {
    return not_provided3(instance, "fmi3SetBinary");
}

PYFMI_EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference, size_t*) {
    return not_provided3(instance, "fmi3GetNumberOfVariableDependencies");
}

PYFMI_EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference, size_t[], fmi3ValueReference[], size_t[], fmi3DependencyKind[], size_t) {
    return not_provided3(instance, "fmi3GetVariableDependencies");
}

PYFMI_EXPORT fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3ValueReference[], size_t, const fmi3Float64[], size_t, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetDirectionalDerivative");
}

PYFMI_EXPORT fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3ValueReference[], size_t, const fmi3Float64[], size_t, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetAdjointDerivative");
}

PYFMI_EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return not_provided3(instance, "fmi3EnterConfigurationMode");
}

PYFMI_EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return not_provided3(instance, "fmi3ExitConfigurationMode");
}

PYFMI_EXPORT fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[], fmi3UInt64[], fmi3IntervalQualifier[]) {
    return not_provided3(instance, "fmi3GetIntervalFraction");
}

PYFMI_EXPORT fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[], fmi3UInt64[]) {
    return not_provided3(instance, "fmi3GetShiftFraction");
}

PYFMI_EXPORT fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
    return not_provided3(instance, "fmi3SetIntervalDecimal");
}

PYFMI_EXPORT fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[], const fmi3UInt64[]) {
    return not_provided3(instance, "fmi3SetIntervalFraction");
}

PYFMI_EXPORT fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
    return not_provided3(instance, "fmi3SetShiftDecimal");
}

PYFMI_EXPORT fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[], const fmi3UInt64[]) {
    return not_provided3(instance, "fmi3SetShiftFraction");
}

PYFMI_EXPORT fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return not_provided3(instance, "fmi3EvaluateDiscreteStates");
}

PYFMI_EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return not_provided3(instance, "fmi3EnterContinuousTimeMode");
}

PYFMI_EXPORT fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean, fmi3Boolean*, fmi3Boolean*) {
    return not_provided3(instance, "fmi3CompletedIntegratorStep");
}

PYFMI_EXPORT fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64) {
    return not_provided3(instance, "fmi3SetTime");
}

PYFMI_EXPORT fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3SetContinuousStates");
}

PYFMI_EXPORT fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetContinuousStateDerivatives");
}

PYFMI_EXPORT fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetEventIndicators");
}

PYFMI_EXPORT fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetContinuousStates");
}

PYFMI_EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetNominalsOfContinuousStates");
}

PYFMI_EXPORT fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t*) {
    return not_provided3(instance, "fmi3GetNumberOfEventIndicators");
}

PYFMI_EXPORT fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t*) {
    return not_provided3(instance, "fmi3GetNumberOfContinuousStates");
}

PYFMI_EXPORT fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int32[], fmi3Float64[], size_t) {
    return not_provided3(instance, "fmi3GetOutputDerivatives");
}

PYFMI_EXPORT fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference, fmi3Float64) {
    return not_provided3(instance, "fmi3ActivateModelPartition");
}
