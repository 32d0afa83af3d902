/* Instantiate / initialise / step / FMU-state / reset / free cycles through the FMI 2.0 API of
 * a gearsym FMU, Model Exchange and Co-Simulation alternately, with calls that must be refused.
 * Linked against the FMU's binary and run under valgrind by tests/test_fmu.py.
 *
 *   fmi2_cycles GUID CYCLES NX     prints "refused R logged L" */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

static int n_log = 0;
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status st,
                   fmi2String cat, fmi2String fmt, ...)
{
    (void)env; (void)name; (void)st; (void)cat; (void)fmt;
    n_log++;
}

int main(int argc, char **argv)
{
    const char *guid = argc > 1 ? argv[1] : "";
    int cycles = argc > 2 ? atoi(argv[2]) : 100;
    size_t nx = argc > 3 ? (size_t)atoi(argv[3]) : 0;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int k, bad = 0;
    for (k = 0; k < cycles; k++) {
        fmi2Type type = (k % 2) ? fmi2CoSimulation : fmi2ModelExchange;
        fmi2Component c = fmi2Instantiate("i", type, guid, "", &cb, fmi2False, fmi2False);
        fmi2Component d = fmi2Instantiate("j", type, "{wrong}", "", &cb, fmi2False, fmi2False);
        fmi2ValueReference vr[2] = {0, 99999};
        fmi2Real v[2];
        fmi2FMUstate s = NULL;
        size_t sz = 0;
        if (c == NULL || d != NULL) { printf("instantiate\n"); return 2; }
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        bad += fmi2GetReal(c, vr, 2, v) == fmi2Error;
        bad += fmi2GetReal(c, NULL, 1, v) == fmi2Error;
        bad += fmi2GetReal(NULL, vr, 1, v) == fmi2Error;
        if (type == fmi2CoSimulation) {
            fmi2DoStep(c, 0.0, 0.01, fmi2True);
            bad += fmi2DoStep(c, 0.01, -1.0, fmi2True) == fmi2Error;
        } else {
            fmi2Real *x = malloc(nx * sizeof *x), *dx = malloc(nx * sizeof *dx), z[2];
            fmi2EventInfo info;
            fmi2NewDiscreteStates(c, &info);
            fmi2EnterContinuousTimeMode(c);
            fmi2GetContinuousStates(c, x, nx);
            fmi2SetTime(c, 0.001);
            fmi2SetContinuousStates(c, x, nx);
            fmi2GetDerivatives(c, dx, nx);
            fmi2GetEventIndicators(c, z, 2);
            bad += fmi2GetDerivatives(c, dx, nx - 1) == fmi2Error;
            bad += fmi2NewDiscreteStates(c, &info) == fmi2Error;  /* wrong state */
            free(x);
            free(dx);
        }
        fmi2GetFMUstate(c, &s);
        fmi2SerializedFMUstateSize(c, s, &sz);
        {
            fmi2Byte *buf = malloc(sz);
            fmi2FMUstate s2 = NULL;
            fmi2SerializeFMUstate(c, s, buf, sz);
            fmi2DeSerializeFMUstate(c, buf, sz, &s2);
            fmi2SetFMUstate(c, s2);
            fmi2FreeFMUstate(c, &s2);
            free(buf);
        }
        fmi2FreeFMUstate(c, &s);
        fmi2Reset(c);
        fmi2FreeInstance(c);
        fmi2FreeInstance(NULL);
    }
    printf("refused %d logged %d\n", bad, n_log);
    return 0;
}
