/* SPDX-License-Identifier: MIT */
/*
 * qfilter version and ABI identity.
 *
 * QF_VERSION_* is the release; the Makefile, CMakeLists.txt and qfilter.pc
 * read it from this file (one place). QF_ABI_VERSION is the number of the
 * shared library's SONAME (libqfilter.so.QF_ABI_VERSION): it changes with
 * every incompatible change of a public struct or function.
 *
 * The public structs are sized by the capacity macros (QF_MAX_TAPS,
 * QF_MAX_TRACE, qfilter/types.h), so an application compiled with other
 * values than the library would hand it objects of the wrong size. As zlib
 * does with deflateInit(), qf_chain_init() and qf_fx_chain_init() are macros
 * that pass what the caller was compiled with (QF_ABI_VERSION, the
 * capacities, sizeof of the structs) to qf_chain_init_abi() and
 * qf_fx_chain_init_abi(), which return QF_ERR_ABI on any difference and do
 * nothing else. Users of the typed per-family API (qf_spfir_init, ...) call
 * qf_abi_check() once at start for the same check.
 */
#ifndef QFILTER_VERSION_H
#define QFILTER_VERSION_H

#include "qfilter/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QF_VERSION_MAJOR  0
#define QF_VERSION_MINOR  1
#define QF_VERSION_PATCH  0
#define QF_VERSION_STRING "0.1.0"
/* MAJOR * 10000 + MINOR * 100 + PATCH, for #if */
#define QF_VERSION_NUMBER (QF_VERSION_MAJOR * 10000 + QF_VERSION_MINOR * 100 + QF_VERSION_PATCH)
#define QF_ABI_VERSION    0

/* The library's version string (QF_VERSION_STRING of its build). */
const char *qf_version(void);

/* The library's own build values, for bindings that allocate by them. */
int qf_abi_version(void);
int qf_max_taps(void);
int qf_max_trace(void);

/* QF_OK if abi_version, max_taps and max_trace are the library's, else
 * QF_ERR_ABI. Call it as qf_abi_check() (the macro passes the caller's). */
qf_status qf_abi_check_(int abi_version, int max_taps, int max_trace);
#define qf_abi_check() qf_abi_check_(QF_ABI_VERSION, QF_MAX_TAPS, QF_MAX_TRACE)

#ifdef __cplusplus
}
#endif
#endif
