/* A minimal FMI 2.0 Co-Simulation host, the same source for Linux (dlopen) and Windows
 * (LoadLibrary, built with mingw-w64 and run under wine): loads one FMU's binary, sets
 * start values, initializes, takes N steps and prints the values asked for, one
 * "vr=value" per line with every digit (%.17g), so two builds' results compare exactly.
 *
 *   fmi2host LIBRARY GUID RESOURCE_URI STEPS STEP [set VR=VALUE]... [get VR]...
 *
 * Exit status 0 when every call returned fmi2OK, else 1 with the failing call named. */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library;
static library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library l, const char *name) { return (void *)GetProcAddress(l, name); }
static unsigned long load_error(void) { return GetLastError(); }
#else
#include <dlfcn.h>
typedef void *library;
static library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library l, const char *name) { return dlsym(l, name); }
static unsigned long load_error(void) { return 0; }
#endif

typedef void *component;
typedef int status;
typedef struct {
  void (*logger)(void *, const char *, status, const char *, const char *, ...);
  void *(*allocate)(size_t, size_t);
  void (*free)(void *);
  void *step_finished;
  void *environment;
} callbacks;

typedef component (*instantiate_t)(const char *, int, const char *, const char *, const callbacks *, int, int);
typedef status (*setup_t)(component, int, double, double, int, double);
typedef status (*plain_t)(component);
typedef status (*set_real_t)(component, const unsigned *, size_t, const double *);
typedef status (*get_real_t)(component, const unsigned *, size_t, double *);
typedef status (*do_step_t)(component, double, double, int);
typedef void (*free_t)(component);

static void logger(void *env, const char *name, status s, const char *category, const char *message, ...) {
  (void)env;
  va_list args;
  va_start(args, message);
  fprintf(stderr, "[%s] %s (%d): ", name, category, s);
  vfprintf(stderr, message, args);
  fprintf(stderr, "\n");
  va_end(args);
}

static void *find(library l, const char *name) {
  void *f = symbol(l, name);
  if (!f) {
    fprintf(stderr, "fmi2host: %s is not exported\n", name);
    exit(1);
  }
  return f;
}

static void check(status s, const char *what) {
  if (s != 0) {
    fprintf(stderr, "fmi2host: %s returned status %d\n", what, s);
    exit(1);
  }
}

int main(int argc, char **argv) {
  if (argc < 6) {
    fprintf(stderr, "usage: fmi2host LIBRARY GUID RESOURCE_URI STEPS STEP [set VR=VALUE]... [get VR]...\n");
    return 2;
  }
  library lib = open_library(argv[1]);
  if (!lib) {
    fprintf(stderr, "fmi2host: cannot load %s (error %lu)\n", argv[1], load_error());
    return 1;
  }
  callbacks cb = {logger, calloc, free, NULL, NULL};
  component c = ((instantiate_t)find(lib, "fmi2Instantiate"))("host", 1 /* fmi2CoSimulation */, argv[2], argv[3], &cb, 0, 0);
  if (!c) {
    fprintf(stderr, "fmi2host: fmi2Instantiate failed\n");
    return 1;
  }
  long steps = atol(argv[4]);
  double h = atof(argv[5]);
  set_real_t set_real = (set_real_t)find(lib, "fmi2SetReal");
  get_real_t get_real = (get_real_t)find(lib, "fmi2GetReal");
  check(((setup_t)find(lib, "fmi2SetupExperiment"))(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
  check(((plain_t)find(lib, "fmi2EnterInitializationMode"))(c), "fmi2EnterInitializationMode");
  for (int i = 6; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "set") == 0) {
      unsigned vr;
      double value;
      if (sscanf(argv[i + 1], "%u=%lf", &vr, &value) != 2) {
        fprintf(stderr, "fmi2host: set %s: not VR=VALUE\n", argv[i + 1]);
        return 2;
      }
      check(set_real(c, &vr, 1, &value), "fmi2SetReal");
    }
  }
  check(((plain_t)find(lib, "fmi2ExitInitializationMode"))(c), "fmi2ExitInitializationMode");
  do_step_t do_step = (do_step_t)find(lib, "fmi2DoStep");
  for (long k = 0; k < steps; k++) check(do_step(c, k * h, h, 1), "fmi2DoStep");
  for (int i = 6; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "get") == 0) {
      unsigned vr = (unsigned)strtoul(argv[i + 1], NULL, 10);
      double value;
      check(get_real(c, &vr, 1, &value), "fmi2GetReal");
      printf("%u=%.17g\n", vr, value);
    }
  }
  check(((plain_t)find(lib, "fmi2Terminate"))(c), "fmi2Terminate");
  ((free_t)find(lib, "fmi2FreeInstance"))(c);
  return 0;
}
