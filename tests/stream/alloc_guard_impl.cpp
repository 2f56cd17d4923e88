// SPDX-License-Identifier: MIT
// The one definition of the counting operator new/delete for hapticon_stream_tests
// (tests/support/alloc_guard.hpp).
#define HAPTICON_ALLOC_GUARD_IMPLEMENTATION
#include "alloc_guard.hpp"
