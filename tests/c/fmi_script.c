/*
 * fmi_script: a C host that runs a script of FMI 2.0 calls on one FMU instance
 * and prints every status, so that the tests can check what an FMU's binary
 * returns (tests/external/test_native_wrapper.py, test_clean_exit.py).
 * It links no libpython, sets nothing up, and ends with exit() (not _exit()):
 * the libraries' exit-time code runs, which is what pythonfmu 0.7.0's binary
 * got wrong and our wrapper (orchestration/build/native) must get right.
 *
 *   fmi_script [-q] DIR IDENTIFIER GUID COMMAND...
 *
 * DIR: an unzipped FMU, an absolute path (the resource location is file://DIR/resources).
 * -q: fmi2Instantiate with loggingOn = fmi2False (default fmi2True).
 * Commands:  setup | enter | exit | term | free | reset
 *            real VR=VALUE | int VR=VALUE | bool VR=0/1 | str VR=TEXT
 *            getreal VR | getint VR | getbool VR | getstr VR
 *            step T H          (one fmi2DoStep from T; the next "steps" go on from T + H)
 *            steps N H         (N steps from the last time, stopping at the first status > warning)
 *            getstate | setstate | freestate   (one fmi2FMUstate, kept between commands)
 *            serialize         (serialise the state, deserialise it into a new one, keep that)
 *            status            (fmi2GetRealStatus last successful time, fmi2GetBooleanStatus terminated)
 * Output lines:  "CALL <name> <status>" and "VALUE <vr> <value>", and the FMU's log
 * messages as "LOG <status> <category> <message>" (printf-formatted, as FMI says).
 * Exit status: 0 after the script, 1 if the library or a function is missing,
 * 2 on bad usage or an unknown command, 3 if fmi2Instantiate returned NULL.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env; (void)instance;
    va_list args;
    va_start(args, message);
    printf("LOG %d %s ", (int)status, category ? category : "(null)");
    vprintf(message, args);
    printf("\n");
    va_end(args);
    fflush(stdout);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }

int main(int argc, char **argv) {
    int logging = fmi2True, i = 1;
    if (i < argc && !strcmp(argv[i], "-q")) { logging = fmi2False; i++; }
    if (argc - i < 3) { fprintf(stderr, "usage: fmi_script [-q] DIR ID GUID COMMAND...\n"); return 2; }
    const char *dir = argv[i], *id = argv[i + 1], *guid = argv[i + 2];
    i += 3;
    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "cannot load %s: %s\n", path, dlerror()); return 1; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate)
    LOAD(fmi2Reset) LOAD(fmi2SetReal) LOAD(fmi2SetInteger) LOAD(fmi2SetBoolean) LOAD(fmi2SetString)
    LOAD(fmi2GetReal) LOAD(fmi2GetInteger) LOAD(fmi2GetBoolean) LOAD(fmi2GetString) LOAD(fmi2DoStep)
    LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize)
    LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate) LOAD(fmi2GetRealStatus)
    LOAD(fmi2GetBooleanStatus)

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate(id, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, logging);
    printf("CALL fmi2Instantiate %s\n", c ? "ok" : "NULL");
    fflush(stdout);
    if (!c) { exit(3); }
    fmi2FMUstate state = NULL;
    double t = 0.0;
    for (; i < argc; i++) {
        const char *cmd = argv[i];
        fmi2Status s = fmi2OK;
        const char *name = cmd;
        if (!strcmp(cmd, "setup")) { s = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0); name = "fmi2SetupExperiment"; }
        else if (!strcmp(cmd, "enter")) { s = fmi2EnterInitializationMode(c); name = "fmi2EnterInitializationMode"; }
        else if (!strcmp(cmd, "exit")) { s = fmi2ExitInitializationMode(c); name = "fmi2ExitInitializationMode"; }
        else if (!strcmp(cmd, "term")) { s = fmi2Terminate(c); name = "fmi2Terminate"; }
        else if (!strcmp(cmd, "reset")) { s = fmi2Reset(c); name = "fmi2Reset"; t = 0.0; }
        else if (!strcmp(cmd, "free")) {
            if (state) { fmi2FreeFMUstate(c, &state); }
            fmi2FreeInstance(c); c = NULL; printf("CALL fmi2FreeInstance done\n"); fflush(stdout); continue;
        }
        else if (!strcmp(cmd, "step") && i + 2 < argc) {
            t = strtod(argv[i + 1], NULL);
            double h = strtod(argv[i + 2], NULL);
            s = fmi2DoStep(c, t, h, fmi2True); t += h; i += 2; name = "fmi2DoStep";
        }
        else if (!strcmp(cmd, "steps") && i + 2 < argc) {
            long n = strtol(argv[i + 1], NULL, 10);
            double h = strtod(argv[i + 2], NULL);
            for (long k = 0; k < n && s <= fmi2Warning; k++) { s = fmi2DoStep(c, t, h, fmi2True); t += h; }
            i += 2; name = "fmi2DoStep*";
        }
        else if ((!strcmp(cmd, "real") || !strcmp(cmd, "int") || !strcmp(cmd, "bool") || !strcmp(cmd, "str")) && i + 1 < argc) {
            char *end;
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[++i], &end, 10);
            const char *text = end + 1;
            if (cmd[0] == 'r') { fmi2Real v = strtod(text, NULL); s = fmi2SetReal(c, &vr, 1, &v); name = "fmi2SetReal"; }
            else if (cmd[0] == 'i') { fmi2Integer v = (fmi2Integer)strtol(text, NULL, 10); s = fmi2SetInteger(c, &vr, 1, &v); name = "fmi2SetInteger"; }
            else if (cmd[0] == 'b') { fmi2Boolean v = (fmi2Boolean)strtol(text, NULL, 10); s = fmi2SetBoolean(c, &vr, 1, &v); name = "fmi2SetBoolean"; }
            else { fmi2String v = text; s = fmi2SetString(c, &vr, 1, &v); name = "fmi2SetString"; }
        }
        else if (!strcmp(cmd, "getstate")) { s = fmi2GetFMUstate(c, &state); name = "fmi2GetFMUstate"; }
        else if (!strcmp(cmd, "setstate")) { s = fmi2SetFMUstate(c, state); name = "fmi2SetFMUstate"; }
        else if (!strcmp(cmd, "freestate")) { s = fmi2FreeFMUstate(c, &state); name = "fmi2FreeFMUstate"; }
        else if (!strncmp(cmd, "get", 3) && i + 1 < argc) {
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[++i], NULL, 10);
            if (!strcmp(cmd, "getreal")) { fmi2Real v = -12345; s = fmi2GetReal(c, &vr, 1, &v); name = "fmi2GetReal"; if (s <= fmi2Warning) printf("VALUE %u %.17g\n", vr, v); }
            else if (!strcmp(cmd, "getint")) { fmi2Integer v = -12345; s = fmi2GetInteger(c, &vr, 1, &v); name = "fmi2GetInteger"; if (s <= fmi2Warning) printf("VALUE %u %d\n", vr, v); }
            else if (!strcmp(cmd, "getbool")) { fmi2Boolean v = -1; s = fmi2GetBoolean(c, &vr, 1, &v); name = "fmi2GetBoolean"; if (s <= fmi2Warning) printf("VALUE %u %d\n", vr, v); }
            else { fmi2String v = NULL; s = fmi2GetString(c, &vr, 1, &v); name = "fmi2GetString"; if (s <= fmi2Warning) printf("VALUE %u %s\n", vr, v); }
        }
        else if (!strcmp(cmd, "serialize")) {
            size_t size = 0;
            s = fmi2SerializedFMUstateSize(c, state, &size);
            printf("CALL fmi2SerializedFMUstateSize %d %zu\n", (int)s, size);
            if (s == fmi2OK) {
                fmi2Byte *bytes = malloc(size);
                s = fmi2SerializeFMUstate(c, state, bytes, size);
                printf("CALL fmi2SerializeFMUstate %d\n", (int)s);
                fmi2FMUstate copy = NULL;
                s = fmi2DeSerializeFMUstate(c, bytes, size, &copy);
                printf("CALL fmi2DeSerializeFMUstate %d\n", (int)s);
                free(bytes);
                if (s == fmi2OK) { fmi2FreeFMUstate(c, &state); state = copy; }
            }
            name = "serialize-roundtrip";
        }
        else if (!strcmp(cmd, "status")) {
            fmi2Real last = -1; fmi2Boolean terminated = -1;
            fmi2Status a = fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last);
            fmi2Status b = fmi2GetBooleanStatus(c, fmi2Terminated, &terminated);
            printf("VALUE lastSuccessfulTime %.17g %d\nVALUE terminated %d %d\n", last, (int)a, (int)terminated, (int)b);
            continue;
        }
        else { fprintf(stderr, "unknown command %s\n", cmd); exit(2); }
        printf("CALL %s %d\n", name, (int)s);
        fflush(stdout);
    }
    if (c) { fmi2FreeInstance(c); printf("CALL fmi2FreeInstance done\n"); }
    fflush(stdout);
    exit(0);   /* deliberately exit(), not _exit(): exit-time code must be harmless */
}
