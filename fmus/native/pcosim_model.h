/* The interface between the FMI 2.0 layer (pcosim_fmi2.c) and a native pcosim model.
 *
 * Variables live in the FMI layer's arrays, indexed by value reference: reals r[], integers
 * iv[] and strings s[]; the generated header pcosim_export.h names every index (PC_R_<name>,
 * PC_I_<name>, PC_S_<name>, with '[', ']' and '.' of a name written as '_') and holds the
 * values fixed at export. A model reads its parameters and inputs from the arrays and writes
 * its outputs into r[].
 *
 * Every function returning int gives PC_OK, or PC_REFUSED (nothing changed: the call may be
 * repeated with other input) or PC_FAILED (the model state is undefined), with a one-line
 * message in msg.
 */
#ifndef PCOSIM_MODEL_H
#define PCOSIM_MODEL_H

#include <stddef.h>

#define PC_OK 0
#define PC_REFUSED 1
#define PC_FAILED 2
#define PC_MSG_LEN 512

/* The host's memory functions (FMI's allocateMemory and freeMemory). */
typedef struct {
    void *(*calloc)(size_t n, size_t size);
    void (*free)(void *p);
} PcAlloc;

typedef struct PcModel PcModel;

/* Check the parameters, build the model in its initial state (the inputs in r[] are the
 * initial inputs) and write its outputs into r[]. NULL with msg on invalid parameters. */
PcModel *pc_model_new(const PcAlloc *mem, double *r, const int *iv, const char *const *s, char *msg);

void pc_model_free(PcModel *m);

/* Write the outputs (step derivatives included) for the current state and the inputs in r[]. */
void pc_model_outputs(PcModel *m, double *r);

/* Advance from the communication point t by h > 0 (checked by the caller) with the inputs
 * in r[] (finite, checked by the caller); write the outputs at the step's end into r[]. */
int pc_model_step(PcModel *m, double *r, double t, double h, char *msg);

/* The model state as bytes: its size now, a copy into out (pc_model_state_size bytes) and
 * a restore from such a copy (PC_REFUSED if in does not fit this model). */
size_t pc_model_state_size(const PcModel *m);
void pc_model_save(const PcModel *m, unsigned char *out);
int pc_model_load(PcModel *m, const unsigned char *in, size_t size, char *msg);

#endif
