/*
 * fmu_host: a minimal FMI 2.0 co-simulation host in C, to prove that the
 * FMUs load and step outside Python (issue 4).  It knows nothing of our
 * FMUs: the caller (tests/test_c_host.py) reads modelDescription.xml and
 * passes the model identifier, the GUID and value references.
 *
 *   fmu_host [-l LIBPYTHON] [-e EVERY] [-s VR=VALUE]... [-m]
 *            DIR IDENTIFIER GUID STEP_SIZE STEPS VR...
 *
 *   DIR         an unzipped FMU (with binaries/linux64/IDENTIFIER.so)
 *   -l LIB      dlopen LIB with RTLD_GLOBAL before the FMU (the in-host
 *               alternative to LD_PRELOAD; docs/c_hosts.md)
 *   -s VR=VAL   fmi2SetReal before initialisation (parameters, inputs);
 *               inputs keep that value for the whole run
 *   -e EVERY    print a row every EVERY steps (default: first and last only)
 *   -m          list the numpy extension modules mapped into the process
 *               (to see which site-packages the embedded interpreter used)
 *
 * Output on stdout: "time,VR1,VR2,..." then one CSV row per printed step,
 * %.17g.  FMU log messages go to stderr.  Exit 0 on success, 1 on any FMI
 * failure (with the failing call named on stderr), 2 on bad usage.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define MAX_SETS 256
#define MAX_OUTPUTS 256

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s|%d|%s] ", instance ? instance : "?", (int)status,
            category ? category : "");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

/* End the process without running the libraries' exit-time destructors.
 * pythonfmu 0.7.0's binary (PySlaveInstance.cpp) keeps its interpreter in a
 * static std::shared_ptr and also resets it from an
 * __attribute__((destructor)); at exit() the C++ static destructor runs
 * first, so the second reset is a use-after-free that glibc often reports
 * as "free(): corrupted unsorted chunks" (SIGABRT, exit code 134), even
 * after a clean fmi2FreeInstance (valgrind: invalid read in
 * finalizePythonInterpreter).  _exit after flushing our own output avoids it. */
static void finish(int code) {
    fflush(stdout);
    fflush(stderr);
    _exit(code);
}

static void *symbol(void *library, const char *name) {
    void *address = dlsym(library, name);
    if (!address) {
        fprintf(stderr, "fmu_host: the FMU has no function %s\n", name);
        finish(1);
    }
    return address;
}

static void check(fmi2Status status, const char *call) {
    if (status > fmi2Warning) {
        fprintf(stderr, "fmu_host: %s returned status %d\n", call, (int)status);
        finish(1);
    }
}

static void print_numpy_mappings(void) {
    FILE *maps = fopen("/proc/self/maps", "r");
    char line[4096], last[4096] = "";
    if (!maps) return;
    while (fgets(line, sizeof line, maps)) {
        char *path = strchr(line, '/');
        if (path && strstr(path, "numpy/_core/_multiarray_umath") && strcmp(path, last) != 0) {
            fprintf(stderr, "fmu_host: mapped %s", path);
            strcpy(last, path);
        }
    }
    fclose(maps);
}

static void usage(void) {
    fprintf(stderr, "usage: fmu_host [-l LIBPYTHON] [-e EVERY] [-s VR=VALUE]... [-m] "
                    "DIR IDENTIFIER GUID STEP_SIZE STEPS VR...\n");
    exit(2);
}

int main(int argc, char **argv) {
    const char *preload = NULL;
    long every = 0;
    int list_numpy = 0;
    fmi2ValueReference set_vr[MAX_SETS];
    fmi2Real set_value[MAX_SETS];
    size_t n_set = 0;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "-l") && i + 1 < argc) {
            preload = argv[++i];
        } else if (!strcmp(argv[i], "-e") && i + 1 < argc) {
            every = strtol(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "-m")) {
            list_numpy = 1;
        } else if (!strcmp(argv[i], "-s") && i + 1 < argc && n_set < MAX_SETS) {
            char *end;
            set_vr[n_set] = (fmi2ValueReference)strtoul(argv[++i], &end, 10);
            if (*end != '=') usage();
            set_value[n_set++] = strtod(end + 1, NULL);
        } else {
            usage();
        }
    }
    if (argc - i < 6 || argc - i - 5 > MAX_OUTPUTS) usage();
    const char *dir = argv[i], *identifier = argv[i + 1], *guid = argv[i + 2];
    double h = strtod(argv[i + 3], NULL);
    long steps = strtol(argv[i + 4], NULL, 10);
    size_t n_out = (size_t)(argc - i - 5);
    fmi2ValueReference out_vr[MAX_OUTPUTS];
    fmi2Real out_value[MAX_OUTPUTS];
    for (size_t k = 0; k < n_out; k++) out_vr[k] = (fmi2ValueReference)strtoul(argv[i + 5 + k], NULL, 10);
    if (!(h > 0.0) || steps < 0) usage();

    if (preload && !dlopen(preload, RTLD_NOW | RTLD_GLOBAL)) {
        fprintf(stderr, "fmu_host: cannot preload %s: %s\n", preload, dlerror());
        return 1;
    }
    char library_path[4096], resources[4200];
    snprintf(library_path, sizeof library_path, "%s/binaries/linux64/%s.so", dir, identifier);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "fmu_host: cannot load %s: %s\n", library_path, dlerror());
        return 1;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)symbol(library, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)symbol(library, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter =
        (fmi2EnterInitializationModeTYPE *)symbol(library, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave =
        (fmi2ExitInitializationModeTYPE *)symbol(library, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)symbol(library, "fmi2SetReal");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)symbol(library, "fmi2GetReal");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)symbol(library, "fmi2DoStep");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)symbol(library, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)symbol(library, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate(identifier, fmi2CoSimulation, guid, resources, &callbacks,
                                  fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "fmu_host: fmi2Instantiate returned NULL\n");
        finish(1);
    }
    check(setup(c, fmi2False, 0.0, 0.0, fmi2True, h * (double)steps), "fmi2SetupExperiment");
    if (n_set) check(set_real(c, set_vr, n_set, set_value), "fmi2SetReal");
    check(enter(c), "fmi2EnterInitializationMode");
    check(leave(c), "fmi2ExitInitializationMode");

    printf("time");
    for (size_t k = 0; k < n_out; k++) printf(",%u", (unsigned)out_vr[k]);
    printf("\n");
    for (long k = 0; k <= steps; k++) {
        if (k > 0) check(do_step(c, (double)(k - 1) * h, h, fmi2True), "fmi2DoStep");
        if (k == 0 || k == steps || (every > 0 && k % every == 0)) {
            check(get_real(c, out_vr, n_out, out_value), "fmi2GetReal");
            printf("%.17g", (double)k * h);
            for (size_t j = 0; j < n_out; j++) printf(",%.17g", out_value[j]);
            printf("\n");
        }
    }
    fflush(stdout);
    if (list_numpy) print_numpy_mappings();
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    finish(0);
    return 0;
}
