/* Workload W with SUNDIALS CVODE: the paper's quarter car from rest for 30 s at 1, 2, 5, 10
 * and 20 Hz, every damper switch located by CVODE's root finding on dy2/dt with the mode's
 * direction (CVodeRootInit, CVodeSetRootDirection), then CVodeReInit in the other mode.
 * Adams–Moulton with fixed-point iteration (the non-stiff setting), rtol 1e-10, atol 1e-12.
 *
 * Usage: cvode_w OUT.json [repeats]. Times W in this process (median of the repeats) and
 * writes {"method", "seconds", "runs": [{"f_hz", "switches": [...]}]}. Built by peers.sh. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#define M1 36.0
#define M2 240.0
#define C1 50.0
#define K1 160e3
#define K2 16e3
#define CM 515.0
#define CP 2750.0
#define RTOL 1e-10
#define ATOL 1e-12
#define T_END 30.0
#define MAX_SWITCHES 4096

typedef struct {
  double w;
  int rebound;
} Car;

static int rhs(sunrealtype t, N_Vector y, N_Vector dy, void *data) {
  const Car *car = (const Car *)data;
  const double *x = N_VGetArrayPointer(y);
  double *d = N_VGetArrayPointer(dy);
  double c2 = car->rebound ? CP : CM;
  double q = 1.0 / M1 + 1.0 / M2;
  d[0] = x[2];
  d[1] = x[3];
  d[2] = (-K1 * x[0] + K2 * x[1] - C1 * x[2] + c2 * x[3]) / M1 + car->w * car->w * sin(car->w * t);
  d[3] = K1 / M1 * x[0] - q * K2 * x[1] + C1 / M1 * x[2] - q * c2 * x[3];
  return 0;
}

static int guard(sunrealtype t, N_Vector y, sunrealtype *g, void *data) {
  (void)t;
  (void)data;
  g[0] = N_VGetArrayPointer(y)[3];
  return 0;
}

/* One frequency; returns the number of switches written to `out`. */
static int run(double f_hz, double *out, SUNContext ctx) {
  Car car = {2.0 * M_PI * f_hz, 0};
  N_Vector y = N_VNew_Serial(4, ctx);
  double *x = N_VGetArrayPointer(y);
  x[0] = 0.0;
  x[1] = 0.0;
  x[2] = -car.w;
  x[3] = 0.0;
  void *mem = CVodeCreate(CV_ADAMS, ctx);
  SUNNonlinearSolver nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
  double t = 0.0;
  int n = 0;
  if (CVodeInit(mem, rhs, 0.0, y) || CVodeSStolerances(mem, RTOL, ATOL) ||
      CVodeSetUserData(mem, &car) || CVodeSetNonlinearSolver(mem, nls) ||
      CVodeSetMaxNumSteps(mem, 10000000) || CVodeRootInit(mem, 1, guard)) {
    fprintf(stderr, "cvode_w: set-up failed\n");
    exit(1);
  }
  int dir = 1; /* compression: dy2/dt rising */
  CVodeSetRootDirection(mem, &dir);
  while (t < T_END) {
    int flag = CVode(mem, T_END, y, &t, CV_NORMAL);
    if (flag == CV_ROOT_RETURN) {
      if (n < MAX_SWITCHES) out[n++] = t;
      car.rebound = !car.rebound;
      dir = car.rebound ? -1 : 1;
      CVodeReInit(mem, t, y);
      CVodeSetRootDirection(mem, &dir);
    } else if (flag < 0) {
      fprintf(stderr, "cvode_w: CVode failed with flag %d at t = %g\n", flag, t);
      exit(1);
    }
  }
  SUNNonlinSolFree(nls);
  CVodeFree(&mem);
  N_VDestroy(y);
  return n;
}

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: cvode_w OUT.json [repeats]\n");
    return 2;
  }
  int repeats = argc > 2 ? atoi(argv[2]) : 5;
  if (repeats < 1 || repeats > 1000) {
    fprintf(stderr, "cvode_w: repeats must be in 1..=1000\n");
    return 2;
  }
  const double freqs[5] = {1.0, 2.0, 5.0, 10.0, 20.0};
  static double sw[5][MAX_SWITCHES];
  int ns[5];
  double *times = malloc(sizeof(double) * repeats);
  SUNContext ctx;
  if (SUNContext_Create(NULL, &ctx)) return 1;
  for (int r = 0; r < repeats; r++) {
    double t0 = now();
    for (int i = 0; i < 5; i++) ns[i] = run(freqs[i], sw[i], ctx);
    times[r] = now() - t0;
  }
  qsort(times, repeats, sizeof(double), cmp);
  FILE *fh = fopen(argv[1], "w");
  if (!fh) {
    perror(argv[1]);
    return 1;
  }
  fprintf(fh, "{\"method\": \"cvode-adams\", \"seconds\": %.9g, \"runs\": [", times[repeats / 2]);
  for (int i = 0; i < 5; i++) {
    fprintf(fh, "%s{\"f_hz\": %g, \"switches\": [", i ? ", " : "", freqs[i]);
    for (int k = 0; k < ns[i]; k++) fprintf(fh, "%s%.17g", k ? ", " : "", sw[i][k]);
    fprintf(fh, "]}");
  }
  fprintf(fh, "]}\n");
  fclose(fh);
  SUNContext_Free(&ctx);
  free(times);
  return 0;
}
