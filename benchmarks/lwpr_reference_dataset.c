/* The reference LWPR library (Klanke, Vijayakumar & Schaal) on a recorded data set, as written by
 * benchmarks/offline_bench.py --reference: the same training rows in the same order, with the
 * settings this project's data-set rule chose (init_D diagonal, init_alpha, init_S2,
 * add_threshold, norm_in, norm_out; every other setting at the library's default, which are this
 * project's defaults too). Only this driver is ours; the library is built outside the project
 * (docs/lwpr.md "Speed").
 *
 * usage: lwpr_reference_dataset STREAM PASSES PREDICTIONS
 * STREAM: raw float64: n_in, n_out, n_train, n_test; init_D's diagonal (n_in); init_alpha,
 * init_S2, add_threshold; norm_in (n_in); norm_out (n_out); the training inputs (n_train rows
 * of n_in), outputs (n_train rows of n_out), the test inputs (n_test rows of n_in). Writes the
 * test predictions (raw float64, n_test rows of n_out) to PREDICTIONS and prints "<seconds of
 * the updates> <RFs per output ...> <RFs with more than 2 projections>". */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "lwpr.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double *take(FILE *f, size_t n) {
    double *a = malloc(sizeof(double) * (n ? n : 1));
    if (a == NULL || fread(a, sizeof(double), n, f) != n) {
        fprintf(stderr, "lwpr_reference_dataset: the stream is shorter than its header says\n");
        exit(1);
    }
    return a;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s STREAM PASSES PREDICTIONS\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (f == NULL) {
        fprintf(stderr, "lwpr_reference_dataset: cannot read %s\n", argv[1]);
        return 1;
    }
    double *head = take(f, 4);
    int n_in = (int)head[0], n_out = (int)head[1], n_train = (int)head[2], n_test = (int)head[3];
    int passes = atoi(argv[2]);
    double *init_D = take(f, n_in), *scalars = take(f, 3);
    double *norm_in = take(f, n_in), *norm_out = take(f, n_out);
    double *X = take(f, (size_t)n_train * n_in), *Y = take(f, (size_t)n_train * n_out);
    double *T = take(f, (size_t)n_test * n_in);
    fclose(f);

    LWPR_Model model;
    if (!lwpr_init_model(&model, n_in, n_out, NULL)) return 1;
    lwpr_set_init_D_diagonal(&model, init_D);
    lwpr_set_init_alpha(&model, scalars[0]);
    model.init_S2 = scalars[1];
    model.add_threshold = scalars[2];
    for (int i = 0; i < n_in; i++) model.norm_in[i] = norm_in[i];
    for (int i = 0; i < n_out; i++) model.norm_out[i] = norm_out[i];
    double t0 = now();
    for (int p = 0; p < passes; p++)
        for (int i = 0; i < n_train; i++)
            lwpr_update(&model, X + (size_t)i * n_in, Y + (size_t)i * n_out, NULL, NULL);
    double spent = now() - t0;

    FILE *g = fopen(argv[3], "wb");
    if (g == NULL) return 1;
    double *y = malloc(sizeof(double) * n_out);
    for (int i = 0; i < n_test; i++) {
        lwpr_predict(&model, T + (size_t)i * n_in, 0.001, y, NULL, NULL);
        fwrite(y, sizeof(double), n_out, g);
    }
    fclose(g);
    printf("%.6f", spent);
    int more = 0;
    for (int o = 0; o < n_out; o++) {
        printf(" %d", model.sub[o].numRFS);
        for (int k = 0; k < model.sub[o].numRFS; k++) more += model.sub[o].rf[k]->nReg > 2;
    }
    printf(" %d\n", more);
    lwpr_free_model(&model);
    return 0;
}
