// What a job's state means, for chuted and `chute` alike (both link the
// service's messages; neither includes the other's code). The transitions
// between states are chuted's, stated in server/job_lifecycle.h.
#pragma once

#include "chute/v1/chute_service.pb.h"

namespace chute {

// SUCCEEDED, FAILED or CANCELLED: the job's events end with this state
// (an ExtendJob of a SUCCEEDED job starts new ones).
inline bool is_terminal(v1::Job::State state) {
  return state == v1::Job::SUCCEEDED || state == v1::Job::FAILED || state == v1::Job::CANCELLED;
}

}  // namespace chute
