/* A minimal FMI 3.0 Co-Simulation host, the twin of fmi2host.c (the same source for Linux
 * and, built with mingw-w64, for Windows under wine): loads one FMU's binary, sets Float64
 * start values, initializes, takes N steps and prints "vr=value" (%.17g) per value asked.
 *
 *   fmi3host LIBRARY INSTANTIATION_TOKEN RESOURCE_PATH STEPS STEP [set VR=VALUE]... [get VR]...
 *
 * Exit status 0 when every call returned fmi3OK, else 1 with the failing call named. */

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library;
static library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library l, const char *name) { return (void *)GetProcAddress(l, name); }
#else
#include <dlfcn.h>
typedef void *library;
static library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library l, const char *name) { return dlsym(l, name); }
#endif

typedef void *instance;
typedef int status;
typedef void (*log_t)(void *, status, const char *, const char *);
typedef instance (*instantiate_t)(const char *, const char *, const char *, bool, bool, bool, bool,
                                  const unsigned *, size_t, void *, log_t, void *);
typedef status (*enter_init_t)(instance, bool, double, double, bool, double);
typedef status (*plain_t)(instance);
typedef status (*set_t)(instance, const unsigned *, size_t, const double *, size_t);
typedef status (*get_t)(instance, const unsigned *, size_t, double *, size_t);
typedef status (*do_step_t)(instance, double, double, bool, bool *, bool *, bool *, double *);
typedef void (*free_t)(instance);

static void logger(void *env, status s, const char *category, const char *message) {
  (void)env;
  fprintf(stderr, "%s (%d): %s\n", category, s, message);
}

static void *find(library l, const char *name) {
  void *f = symbol(l, name);
  if (!f) {
    fprintf(stderr, "fmi3host: %s is not exported\n", name);
    exit(1);
  }
  return f;
}

static void check(status s, const char *what) {
  if (s != 0) {
    fprintf(stderr, "fmi3host: %s returned status %d\n", what, s);
    exit(1);
  }
}

int main(int argc, char **argv) {
  if (argc < 6) {
    fprintf(stderr, "usage: fmi3host LIBRARY TOKEN RESOURCE_PATH STEPS STEP [set VR=VALUE]... [get VR]...\n");
    return 2;
  }
  library lib = open_library(argv[1]);
  if (!lib) {
    fprintf(stderr, "fmi3host: cannot load %s\n", argv[1]);
    return 1;
  }
  instance c = ((instantiate_t)find(lib, "fmi3InstantiateCoSimulation"))(
      "host", argv[2], argv[3], false, false, false, false, NULL, 0, NULL, logger, NULL);
  if (!c) {
    fprintf(stderr, "fmi3host: fmi3InstantiateCoSimulation failed\n");
    return 1;
  }
  long steps = atol(argv[4]);
  double h = atof(argv[5]);
  set_t set = (set_t)find(lib, "fmi3SetFloat64");
  get_t get = (get_t)find(lib, "fmi3GetFloat64");
  check(((enter_init_t)find(lib, "fmi3EnterInitializationMode"))(c, false, 0.0, 0.0, false, 0.0),
        "fmi3EnterInitializationMode");
  for (int i = 6; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "set") == 0) {
      unsigned vr;
      double value;
      if (sscanf(argv[i + 1], "%u=%lf", &vr, &value) != 2) {
        fprintf(stderr, "fmi3host: set %s: not VR=VALUE\n", argv[i + 1]);
        return 2;
      }
      check(set(c, &vr, 1, &value, 1), "fmi3SetFloat64");
    }
  }
  check(((plain_t)find(lib, "fmi3ExitInitializationMode"))(c), "fmi3ExitInitializationMode");
  do_step_t do_step = (do_step_t)find(lib, "fmi3DoStep");
  for (long k = 0; k < steps; k++) {
    bool event, stop, early;
    double last;
    check(do_step(c, k * h, h, true, &event, &stop, &early, &last), "fmi3DoStep");
    if (event || stop || early) {
      fprintf(stderr, "fmi3host: fmi3DoStep asked for an event, a stop or returned early\n");
      return 1;
    }
  }
  for (int i = 6; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "get") == 0) {
      unsigned vr = (unsigned)strtoul(argv[i + 1], NULL, 10);
      double value;
      check(get(c, &vr, 1, &value, 1), "fmi3GetFloat64");
      printf("%u=%.17g\n", vr, value);
    }
  }
  check(((plain_t)find(lib, "fmi3Terminate"))(c), "fmi3Terminate");
  ((free_t)find(lib, "fmi3FreeInstance"))(c);
  return 0;
}
