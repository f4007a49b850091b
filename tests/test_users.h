// The users of the daemon tests that need several (two users and an
// admin), with their tokens: one set, so that the gRPC and the web view's
// tests speak of the same people.
#pragma once

#include "tests/chuted_harness.h"

namespace chute::test_support {

inline const TestUser kAlice{"alice", "user", "alice-7f3c0d9e"};
inline const TestUser kBob{"bob", "user", "bob-52aa81c4"};
inline const TestUser kRoot{"root", "admin", "root-e01b6f27"};

}  // namespace chute::test_support
