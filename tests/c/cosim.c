/* The packed FMUs through the official FMI 2.0 C API, as a C importer sees them.
 *
 * Compiled against the official headers (fmi2Functions.h, shipped in the fmpy wheel:
 * .venv/lib/python3.X/site-packages/fmpy/c-code); scripts/test.sh builds and runs it,
 * natively and under valgrind memcheck. Usage:
 *
 *     cosim DIR [--quick]
 *
 * DIR holds the unpacked FMUs: DIR/Robot2R, DIR/VSC, DIR/PID, each with its
 * modelDescription.xml and binaries/linux64/<id>.so. Each .so is loaded with dlopen; the
 * GUID and the value references are read from the modelDescription (string search).
 *
 * 1. closed loop: Robot2R + two VSC (joint 1 first-order, joint 2 second-order surface,
 *    whose algebraic loop through ddq2 is iterated), Gauss-Seidel, 1 ms, a few seconds;
 *    the arm must approach its references;
 * 2. FMU state: in the middle of the run every FMU's state is taken, serialized,
 *    deserialized, and the run is repeated from it: bit-identical, with every state freed;
 * 3. 1000 instantiate/free cycles of each FMU (some initialised and stepped, some
 *    refused: wrong GUID, an fmuType that is neither interface), with FMU states left to
 *    free (tests/c/me.c drives the Model Exchange interface);
 * 4. threads: several closed loops (different joints and controllers, so several
 *    instances of every FMU) run concurrently on pthreads give bit-identical results to
 *    the same loops run one after the other.
 * Exit status 0 when everything holds; every failure is printed.
 */
#define _GNU_SOURCE
#define PROG "cosim"
#include <pthread.h>

#include "importer.h"

/* ---------------------------------------------------------------- closed loop */

enum { ROBOT, J1, J2 };

typedef struct {
    const Fmu *robot, *ctl[2];
    fmi2Component c[3];
    fmi2CallbackFunctions cb[3];
    Log log[3];
    /* value references */
    fmi2ValueReference r_tau[2], r_q[2], r_dq[2], r_ddq[2], r_energy, r_impacts[2];
    fmi2ValueReference k_in[2][6]; /* q_ref dq_ref ddq_ref q dq ddq (PID: 4 of them) */
    fmi2ValueReference k_tau[2];
    int n_in[2];
    double q_ref[2];
    double t;
} Loop;

/* One communication step's exchange and the three doSteps; Gauss-Seidel with the
 * algebraic loop (controller tau -> robot ddq -> second-order VSC) iterated 3 times. */
static void exchange(Loop *L) {
    double q[2], dq[2], ddq[2], tau[2] = {0, 0};
    CHECK(L->robot->getReal(L->c[ROBOT], L->r_q, 2, q));
    CHECK(L->robot->getReal(L->c[ROBOT], L->r_dq, 2, dq));
    for (int it = 0; it < 3; it++) {
        CHECK(L->robot->getReal(L->c[ROBOT], L->r_ddq, 2, ddq));
        for (int j = 0; j < 2; j++) {
            double in[6] = {L->q_ref[j], 0.0, 0.0, q[j], dq[j], ddq[j]};
            if (L->n_in[j] == 4) { /* PID: q_ref dq_ref q dq */
                in[2] = q[j];
                in[3] = dq[j];
            }
            CHECK(L->ctl[j]->setReal(L->c[J1 + j], L->k_in[j], (size_t)L->n_in[j], in));
            CHECK(L->ctl[j]->getReal(L->c[J1 + j], &L->k_tau[j], 1, &tau[j]));
        }
        CHECK(L->robot->setReal(L->c[ROBOT], L->r_tau, 2, tau));
    }
}

static void step(Loop *L, double h) {
    exchange(L);
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? L->robot : L->ctl[k - 1];
        CHECK(f->doStep(L->c[k], L->t, h, fmi2True));
    }
    L->t += h;
}

/* Sets up a loop: joint models, controllers (VSC order or PID), references. */
static void loop_init(Loop *L, const Fmu *robot, const Fmu *c1, const Fmu *c2, int model1,
                      int model2, int order1, int order2, const char *name) {
    memset(L, 0, sizeof *L);
    L->robot = robot;
    L->ctl[0] = c1;
    L->ctl[1] = c2;
    L->q_ref[0] = 0.2;
    L->q_ref[1] = -0.3;
    char n[160];
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? robot : L->ctl[k - 1];
        snprintf(n, sizeof n, "%s.%d", name, k);
        L->c[k] = instantiate(f, n, &L->log[k], &L->cb[k]);
        CHECK(f->setupExperiment(L->c[k], fmi2False, 0.0, 0.0, fmi2False, 0.0));
    }
    const char *names[2][4] = {{"tau1", "q1", "dq1", "ddq1"}, {"tau2", "q2", "dq2", "ddq2"}};
    for (int j = 0; j < 2; j++) {
        L->r_tau[j] = vr(robot, names[j][0]);
        L->r_q[j] = vr(robot, names[j][1]);
        L->r_dq[j] = vr(robot, names[j][2]);
        L->r_ddq[j] = vr(robot, names[j][3]);
    }
    L->r_energy = vr(robot, "energy");
    L->r_impacts[0] = vr(robot, "impacts1");
    L->r_impacts[1] = vr(robot, "impacts2");
    fmi2ValueReference models[2] = {vr(robot, "model1"), vr(robot, "model2")};
    fmi2Integer codes[2] = {model1, model2};
    CHECK(robot->setInteger(L->c[ROBOT], models, 2, codes));
    fmi2ValueReference dec = vr(robot, "decoupled");
    fmi2Boolean no = fmi2False;
    CHECK(robot->setBoolean(L->c[ROBOT], &dec, 1, &no));
    int orders[2] = {order1, order2};
    for (int j = 0; j < 2; j++) {
        const Fmu *f = L->ctl[j];
        if (strcmp(f->id, "PID") == 0) {
            const char *in[4] = {"q_ref", "dq_ref", "q", "dq"};
            for (int i = 0; i < 4; i++) L->k_in[j][i] = vr(f, in[i]);
            L->n_in[j] = 4;
        } else {
            const char *in[6] = {"q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq"};
            for (int i = 0; i < 6; i++) L->k_in[j][i] = vr(f, in[i]);
            L->n_in[j] = 6;
            fmi2ValueReference o = vr(f, "order");
            fmi2Integer code = orders[j];
            CHECK(f->setInteger(L->c[J1 + j], &o, 1, &code));
        }
        L->k_tau[j] = vr(f, "tau");
    }
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? robot : L->ctl[k - 1];
        CHECK(f->enterInitializationMode(L->c[k]));
        CHECK(f->exitInitializationMode(L->c[k]));
    }
}

static void loop_free(Loop *L) {
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? L->robot : L->ctl[k - 1];
        CHECK(f->terminate(L->c[k]));
        f->freeInstance(L->c[k]);
        if (L->log[k].errors) FAIL("%s: %d errors logged", f->id, L->log[k].errors);
    }
}

/* The observable state of a loop: q, dq, ddq, energy (bits compared). */
static void sample(Loop *L, double out[7]) {
    CHECK(L->robot->getReal(L->c[ROBOT], L->r_q, 2, out));
    CHECK(L->robot->getReal(L->c[ROBOT], L->r_dq, 2, out + 2));
    CHECK(L->robot->getReal(L->c[ROBOT], L->r_ddq, 2, out + 4));
    CHECK(L->robot->getReal(L->c[ROBOT], &L->r_energy, 1, out + 6));
}

/* Serializes state `s` of instance `c` of `f` and deserializes it into a new state; a
 * truncated copy must be refused with one error logged (into `log`) and no state. */
static fmi2FMUstate round_trip(const Fmu *f, fmi2Component c, fmi2FMUstate s, Log *log) {
    size_t size = 0;
    CHECK(f->serializedFMUstateSize(c, s, &size));
    fmi2Byte *buf = malloc(size);
    CHECK(f->serializeFMUstate(c, s, buf, size));
    fmi2FMUstate back = NULL;
    CHECK(f->deSerializeFMUstate(c, buf, size, &back));
    int before = log->errors;
    log->expect_errors++;
    fmi2FMUstate none = NULL;
    if (f->deSerializeFMUstate(c, buf, size / 2, &none) != fmi2Error || none != NULL)
        FAIL("%s: a truncated state was accepted", f->id);
    log->expect_errors--;
    if (log->errors != before + 1) FAIL("%s: the refused state logged no error", f->id);
    log->errors = before;
    free(buf);
    return back;
}

static void test_closed_loop(const Fmu *robot, const Fmu *vsc, double seconds) {
    Loop L;
    loop_init(&L, robot, vsc, vsc, 0, 0, 1, 2, "loop");
    double h = 1e-3, x[7], e0 = fabs(L.q_ref[0]) + fabs(L.q_ref[1]);
    int n = (int)(seconds / h + 0.5), half = n / 2, rest = n / 5;
    for (int k = 0; k < half; k++) step(&L, h);

    /* FMU state: take, serialize, deserialize; run on; go back; run again */
    fmi2FMUstate saved[3] = {NULL, NULL, NULL}, restored[3];
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? robot : vsc;
        CHECK(f->getFMUstate(L.c[k], &saved[k]));
        CHECK(f->getFMUstate(L.c[k], &saved[k])); /* again, into the same state */
        restored[k] = round_trip(f, L.c[k], saved[k], &L.log[k]);
    }
    double t_saved = L.t, first[7];
    for (int k = 0; k < rest; k++) step(&L, h);
    sample(&L, first);
    for (int k = 0; k < 3; k++) {
        const Fmu *f = k == ROBOT ? robot : vsc;
        CHECK(f->setFMUstate(L.c[k], restored[k]));
        CHECK(f->freeFMUstate(L.c[k], &restored[k]));
        CHECK(f->freeFMUstate(L.c[k], &saved[k]));
        if (saved[k] || restored[k]) FAIL("%s: fmi2FreeFMUstate left the pointer", f->id);
    }
    L.t = t_saved;
    for (int k = 0; k < rest; k++) step(&L, h);
    sample(&L, x);
    if (memcmp(x, first, sizeof x) != 0)
        FAIL("a restored (serialized) FMU state does not continue bit-identically");

    while (L.t < seconds - h / 2) step(&L, h);
    sample(&L, x);
    double e = fabs(L.q_ref[0] - x[0]) + fabs(L.q_ref[1] - x[1]);
    for (int i = 0; i < 7; i++)
        if (!isfinite(x[i])) FAIL("closed loop: output %d is %g", i, x[i]);
    if (!(e < 0.25 * e0)) FAIL("closed loop: error %g after %g s (from %g)", e, seconds, e0);
    double last = 0.0;
    CHECK(robot->getRealStatus(L.c[ROBOT], fmi2LastSuccessfulTime, &last));
    if (fabs(last - seconds) > 1e-9) FAIL("closed loop: time %g, not %g", last, seconds);
    printf("cosim: closed loop Robot2R + 2 VSC, %g s: q = (%.6f, %.6f), |e| %.2e -> %.2e\n",
           seconds, x[0], x[1], e0, e);
    loop_free(&L);
}

/* ------------------------------------------------------ instantiate/free cycles */

static void test_cycles(const Fmu *f, int cycles) {
    Log log = {0, 0};
    fmi2CallbackFunctions cb;
    char name[64];
    for (int i = 0; i < cycles; i++) {
        snprintf(name, sizeof name, "%s-cycle-%d", f->id, i);
        fmi2Component c = instantiate(f, name, &log, &cb);
        switch (i % 4) {
        case 0: /* bare */
            break;
        case 1: { /* initialised, stepped, a state taken and freed, terminated */
            CHECK(f->setupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0));
            CHECK(f->enterInitializationMode(c));
            CHECK(f->exitInitializationMode(c));
            CHECK(f->doStep(c, 0.0, 1e-3, fmi2True));
            fmi2FMUstate s = NULL;
            CHECK(f->getFMUstate(c, &s));
            fmi2FMUstate back = round_trip(f, c, s, &log);
            CHECK(f->freeFMUstate(c, &back));
            CHECK(f->freeFMUstate(c, &s));
            CHECK(f->terminate(c));
            break;
        }
        case 2: { /* refused calls, debug logging, a reset */
            int before = log.errors;
            log.expect_errors = 1;
            double v;
            fmi2ValueReference bad = 100000;
            if (f->getReal(c, &bad, 1, &v) != fmi2Error) FAIL("%s: unknown vr accepted", f->id);
            if (f->doStep(c, 0.0, 1e-3, fmi2True) != fmi2Error)
                FAIL("%s: doStep before init accepted", f->id);
            const char *cats[2] = {"logEvents", "logCalls"};
            CHECK(f->setDebugLogging(c, fmi2True, 2, cats));
            CHECK(f->setDebugLogging(c, fmi2False, 0, NULL));
            CHECK(f->reset(c));
            fmi2FMUstate s = NULL;
            CHECK(f->getFMUstate(c, &s));
            CHECK(f->freeFMUstate(c, &s));
            log.expect_errors = 0;
            if (log.errors != before + 2) FAIL("%s: 2 refusals, %d errors", f->id, log.errors - before);
            log.errors = before;
            break;
        }
        default: { /* wrong GUID, wrong type: NULL, an error logged, nothing leaked */
            fmi2CallbackFunctions cb2;
            Log log2 = {0, 1};
            cb2 = cb;
            cb2.componentEnvironment = &log2;
            if (f->instantiate(name, fmi2CoSimulation, "{not-the-guid}", f->location, &cb2,
                               fmi2False, fmi2False) != NULL)
                FAIL("%s: a wrong GUID was accepted", f->id);
            if (f->instantiate(name, (fmi2Type)7, f->guid, f->location, &cb2, fmi2False,
                               fmi2False) != NULL)
                FAIL("%s: fmuType 7 (neither interface) was accepted", f->id);
            if (f->instantiate(NULL, fmi2CoSimulation, f->guid, f->location, &cb2, fmi2False,
                               fmi2False) != NULL)
                FAIL("%s: a NULL instance name was accepted", f->id);
            if (log2.errors != 3) FAIL("%s: %d errors logged for 3 refusals", f->id, log2.errors);
            break;
        }
        }
        f->freeInstance(c);
    }
    f->freeInstance(NULL); /* a no-op */
    if (log.errors) FAIL("%s: %d unexpected errors in the cycles", f->id, log.errors);
    printf("cosim: %d instantiate/free cycles of %s\n", cycles, f->id);
}

/* ------------------------------------------------------------------- threads */

typedef struct {
    const Fmu *robot, *c1, *c2;
    int model1, model2, order1, order2;
    int steps;
    char name[64];
    double result[7];
    double trace; /* a checksum of every sample, compared as bits */
} Job;

static void *run_job(void *arg) {
    Job *job = (Job *)arg;
    Loop L;
    loop_init(&L, job->robot, job->c1, job->c2, job->model1, job->model2, job->order1,
              job->order2, job->name);
    double x[7];
    job->trace = 0.0;
    for (int k = 0; k < job->steps; k++) {
        step(&L, 1e-3);
        sample(&L, x);
        for (int i = 0; i < 7; i++) job->trace = job->trace * 0.999 + x[i];
    }
    memcpy(job->result, x, sizeof x);
    loop_free(&L);
    return NULL;
}

static void test_threads(const Fmu *robot, const Fmu *vsc, const Fmu *pid, int steps) {
    enum { N = 6 };
    /* (joint models, controllers) chosen so that every FMU has several instances */
    Job jobs[N] = {
        {robot, vsc, vsc, 0, 0, 1, 2, steps, "rigid-vsc", {0}, 0},
        {robot, pid, pid, 1, 1, 1, 1, steps, "friction-pid", {0}, 0},
        {robot, vsc, pid, 2, 2, 2, 1, steps, "backlash-vsc-pid", {0}, 0},
        {robot, pid, vsc, 3, 3, 1, 1, steps, "flexible-pid-vsc", {0}, 0},
        {robot, vsc, vsc, 0, 0, 1, 2, steps, "rigid-vsc-again", {0}, 0},
        {robot, vsc, vsc, 2, 1, 2, 2, steps, "mixed-vsc", {0}, 0},
    };
    Job seq[N];
    memcpy(seq, jobs, sizeof jobs);
    for (int i = 0; i < N; i++) run_job(&seq[i]);
    pthread_t th[N];
    for (int i = 0; i < N; i++)
        if (pthread_create(&th[i], NULL, run_job, &jobs[i]) != 0) {
            fprintf(stderr, "cosim: pthread_create failed\n");
            exit(1);
        }
    for (int i = 0; i < N; i++) pthread_join(th[i], NULL);
    for (int i = 0; i < N; i++) {
        if (memcmp(jobs[i].result, seq[i].result, sizeof seq[i].result) != 0
            || memcmp(&jobs[i].trace, &seq[i].trace, sizeof(double)) != 0)
            FAIL("threads: %s differs from its sequential run", jobs[i].name);
        for (int k = 0; k < 7; k++)
            if (!isfinite(jobs[i].result[k])) FAIL("threads: %s: output %d", jobs[i].name, k);
    }
    if (memcmp(jobs[0].result, jobs[4].result, sizeof jobs[0].result) != 0)
        FAIL("threads: two identical loops differ");
    printf("cosim: %d closed loops on %d threads, %d steps each: bit-identical to sequential\n",
           N, N, steps);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: cosim DIR [--quick]\n");
        return 2;
    }
    int quick = argc > 2 && strcmp(argv[2], "--quick") == 0;
    Fmu robot, vsc, pid;
    load(&robot, argv[1], "Robot2R");
    load(&vsc, argv[1], "VSC");
    load(&pid, argv[1], "PID");

    test_closed_loop(&robot, &vsc, 3.0);
    const Fmu *all[3] = {&robot, &vsc, &pid};
    for (int i = 0; i < 3; i++) test_cycles(all[i], 1000);
    test_threads(&robot, &vsc, &pid, quick ? 300 : 5000);

    unload(&robot);
    unload(&vsc);
    unload(&pid);
    if (failures) {
        fprintf(stderr, "cosim: %d failure(s)\n", failures);
        return 1;
    }
    printf("cosim: all passed\n");
    return 0;
}
