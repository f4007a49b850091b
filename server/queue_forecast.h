// Where each queued job stands: its place in the order the workers will
// take the queued jobs (owners taking turns as fair_share.h decides, each
// owner's own queue by priority then age) and the wall seconds until it
// starts.
//
// The forecast plays the scheduler forward. Each worker is busy until its
// running job's own ETA (the job's latest progress report) runs out; an
// idle one is free now. The worker that frees first takes the next job in
// turn and is then busy for that job's cost (flowing spheres x steps,
// job/job_cost.h) divided by the measured rate (particle-steps per wall
// second of one job: what the running jobs' progress reports show, else
// what they showed last). An owner at --max-running-per-user is passed over
// until one of their jobs ends, as the scheduler does. Behind a running job
// whose ETA is not known yet, or with no rate measured so far, the ETA is
// unknown (and stays unknown for the jobs behind it on that worker); the
// position is known regardless. It cannot foresee jobs submitted later (a
// new owner's job takes its turn before a long queue) or cancels, so an
// ETA is an estimate, refreshed at every call.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace chute::server {

struct ForecastQueued {
  std::string id, owner;
  double particle_steps = 0;  // <= 0: unknown
};
struct ForecastRunning {
  std::string owner;
  double eta_seconds = -1;  // < 0: unknown
};
struct QueuePlace {
  int position = 0;          // 1: the next to start
  double eta_seconds = -1;   // until it starts; < 0: unknown
};

// `queued`: every queued job, each owner's in the order of their own queue
// (owners may interleave). `rate`: particle-steps per second of one job;
// <= 0: not measured. `max_running`: 0 for no limit.
std::map<std::string, QueuePlace> forecast_queue(const std::vector<ForecastQueued>& queued,
                                                 const std::vector<ForecastRunning>& running, int workers,
                                                 const std::string& last_served, int max_running, double rate);

}  // namespace chute::server
