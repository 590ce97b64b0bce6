/* SPDX-License-Identifier: MIT */
/* qfilter umbrella header: everything a user needs. Conventions are stated
 * once, in qfilter/types.h. */
#ifndef QFILTER_QFILTER_H
#define QFILTER_QFILTER_H

#include "qfilter/types.h"
#include "qfilter/version.h"
#include "qfilter/quat.h"
#include "qfilter/guard.h"
#include "qfilter/kernel.h"
#include "qfilter/chain.h"

#endif
