#include "config.h"
#include "model.h"

Status setStartValues(ModelInstance *comp) {
    M(u) = 0.0;
    M(y) = 0.0;
    M(samples) = 0;
    M(ticked) = false;
    return OK;
}

Status calculateValues(ModelInstance *comp) {
    UNUSED(comp);
    return OK;
}

Status getFloat64(ModelInstance *comp, ValueReference vr, double values[], size_t nValues, size_t *index) {
    switch (vr) {
        case vr_time: ASSERT_NVALUES(1); values[(*index)++] = comp->time; return OK;
        case vr_u:    ASSERT_NVALUES(1); values[(*index)++] = M(u); return OK;
        case vr_y:    ASSERT_NVALUES(1); values[(*index)++] = M(y); return OK;
        default:
            logError(comp, "Get Float64 is not allowed for value reference %u.", vr);
            return Error;
    }
}

Status setFloat64(ModelInstance *comp, ValueReference vr, const double values[], size_t nValues, size_t *index) {
    switch (vr) {
        case vr_u: ASSERT_NVALUES(1); M(u) = values[(*index)++]; return OK;
        default:
            logError(comp, "Set Float64 is not allowed for value reference %u.", vr);
            return Error;
    }
}

Status getInt32(ModelInstance *comp, ValueReference vr, int32_t values[], size_t nValues, size_t *index) {
    switch (vr) {
        case vr_samples: ASSERT_NVALUES(1); values[(*index)++] = M(samples); return OK;
        default:
            logError(comp, "Get Int32 is not allowed for value reference %u.", vr);
            return Error;
    }
}

/* fmi3SetClock in event mode: the tick is taken by the next fmi3UpdateDiscreteStates. */
Status activateClock(ModelInstance *comp, ValueReference vr) {
    if (vr != vr_sample) {
        logError(comp, "Value reference %u is not a clock.", vr);
        return Error;
    }
    M(ticked) = true;
    return OK;
}

Status eventUpdate(ModelInstance *comp) {
    if (M(ticked)) {
        M(y) = M(u);
        M(samples)++;
        M(ticked) = false;
    }
    comp->valuesOfContinuousStatesChanged   = false;
    comp->nominalsOfContinuousStatesChanged = false;
    comp->terminateSimulation               = false;
    comp->nextEventTimeDefined              = false;
    comp->newDiscreteStatesNeeded           = false;
    return OK;
}
