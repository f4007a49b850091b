#include "server/job_runner.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>

#include "jobs/job_dir.h"
#include "jobs/job_memory.h"
#include "jobs/run_in_dir.h"
#include "server/progress_proto.h"

namespace chute::server {

namespace fs = std::filesystem;

namespace {

// Turns the core's progress calls into events. Progress goes out at every
// call (the core calls every --progress-interval); Omega and the histogram
// every --histogram-interval while sampling; the store's live stats at most
// once a second.
class ProgressPublisher {
 public:
  ProgressPublisher(const std::string& id, const Options& o, JobSink& sink, Metrics* metrics,
                    const std::string& owner)
      : id_(id), options_(o), sink_(sink), metrics_(metrics), owner_(owner) {}

  void operator()(const Progress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (metrics_) {
      metrics_->job_progress(id_, owner_, p.steps_per_second, last_step_ >= 0 ? p.step - last_step_ : 0);
      last_step_ = p.step;
    }
    v1::JobEvent e;
    *e.mutable_progress() = to_proto(p);
    *live_.mutable_progress() = e.progress();
    sink_.append(std::move(e));
    if (p.phase == Phase::kSample && seconds_since(last_histogram_, now) >= options_.histogram_interval_seconds) {
      last_histogram_ = now;
      if (p.lifetimes > 0) {
        v1::JobEvent h;
        *h.mutable_histogram() = live_histogram(p);
        *live_.mutable_histogram() = h.histogram();
        sink_.append(std::move(h));
      }
      if (p.h > 0.0) {
        v1::JobEvent w;
        *w.mutable_omega() = live_omega(p);
        *live_.mutable_omega() = w.omega();
        sink_.append(std::move(w));
      }
    }
    if (seconds_since(last_store_, now) >= 1.0) {
      last_store_ = now;
      sink_.set_live(live_);
    }
  }

  // A resumed run starts at its checkpoint's step, which its first report
  // only tells: the steps before are not counted again.
  void resuming() { last_step_ = -1; }

  void finish(const RunResults& r) {
    v1::JobEvent h, w;
    *h.mutable_histogram() = final_histogram(r);
    *w.mutable_omega() = final_omega(r);
    *live_.mutable_histogram() = h.histogram();
    *live_.mutable_omega() = w.omega();
    sink_.append(std::move(h));
    sink_.append(std::move(w));
    sink_.set_live(live_);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static double seconds_since(std::optional<Clock::time_point> t, Clock::time_point now) {
    return t ? std::chrono::duration<double>(now - *t).count() : 1e30;
  }

  std::string id_;
  const Options& options_;
  JobSink& sink_;
  Metrics* metrics_;
  std::string owner_;
  std::int64_t last_step_ = 0;  // of the last report, for chuted_steps_total
  v1::LiveStats live_;
  std::optional<Clock::time_point> last_histogram_, last_store_;
};

class HubSink : public JobSink {
 public:
  HubSink(const std::string& id, EventHub& hub, JobStore& store) : id_(id), hub_(hub), store_(store) {}
  void append(v1::JobEvent event) override { hub_.append(id_, std::move(event)); }
  void set_live(const v1::LiveStats& live) override { store_.set_live(id_, live); }

 private:
  std::string id_;
  EventHub& hub_;
  JobStore& store_;
};

void append_log(JobSink& sink, const std::string& level, const std::string& text) {
  v1::JobEvent e;
  e.mutable_log()->set_level(level);
  e.mutable_log()->set_text(text);
  sink.append(std::move(e));
}


}  // namespace

JobOutcome run_job(const std::string& job_id, const fs::path& dir, const std::string& spec_json,
                   const Options& options, const std::atomic<bool>& stop, EventHub& hub, JobStore& store,
                   Metrics* metrics, const std::string& owner, const RunConfig* prepared) {
  HubSink sink(job_id, hub, store);
  return run_job(job_id, dir, spec_json, options, stop, sink, metrics, owner, prepared);
}

JobOutcome run_job(const std::string& job_id, const fs::path& dir, const std::string& spec_json,
                   const Options& options, const std::atomic<bool>& stop, JobSink& sink,
                   Metrics* metrics, const std::string& owner, const RunConfig* prepared) {
  JobOutcome out;
  job::JobMemory memory;  // for the message of an allocation failure
  try {
    // Converted at submit, or (a job queued before this daemon started, a
    // run on a Slurm node) once here from what the job's directory holds.
    RunConfig config = prepared ? *prepared : job::stored_job(spec_json, dir).config;
    memory = job::job_memory(config);
    // The daemon, not the spec, decides how many cores a job gets, and it
    // checkpoints periodically even when the spec asks for none (so that a
    // crash loses little). Neither changes the results.
    config.threads = options.threads_per_job;
    if (config.checkpoint_interval <= 0.0) config.checkpoint_interval = options.checkpoint_interval_tau;

    ProgressPublisher publish(job_id, options, sink, metrics, owner);
    job::DirRunSettings run;
    run.stop = &stop;
    run.progress_interval_seconds = options.progress_interval_seconds;
    run.checkpoint_wall_seconds = 60.0 * options.checkpoint_wall_minutes;
    run.progress = [&publish](const Progress& p) { publish(p); };
    run.starting = [&](job::RunStart how) {
      switch (how) {
        case job::RunStart::kResume:
          append_log(sink, "info", "resuming from " + std::string(job::kCheckpointFile));
          publish.resuming();
          return;
        case job::RunStart::kExtend:  // ExtendJob: the finished run samples on
          append_log(sink, "info", "extending from " + std::string(job::kFinalStateFile));
          return;
        case job::RunStart::kFresh:
          append_log(sink, "info", "started on " + std::to_string(config.threads) + " thread(s)");
          return;
      }
    };
    run.starting_over = [&](const std::string& why) {
      spdlog::warn("job={} user={} cannot resume ({}); starting over", job_id, owner, why);
      append_log(sink, "warn", "cannot resume, starting over: " + why);
    };
    const RunResults results = job::run_job_in_dir(config, spec_json, dir, run);
    if (results.interrupted) {
      out.stopped = true;
      out.reason = "stopped";
      return out;
    }
    publish.finish(results);
    char line[256];
    std::snprintf(line, sizeof line, "done: %lld steps in %.1f s wall, %.3g particle-steps/s",
                  static_cast<long long>(results.steps_equilibrate + results.steps_sample),
                  results.wall_seconds, results.particle_steps_per_second);
    append_log(sink, "info", line);
    out.reason = "finished";
  } catch (const std::bad_alloc&) {
    // This job only: what it had allocated is freed as the exception
    // unwinds, and the daemon and the other jobs go on.
    out.failed = true;
    char text[320];
    std::snprintf(text, sizeof text,
                  "out of memory: the job (%lld spheres, base included; estimated peak %.0f MB) could not "
                  "allocate memory; this machine cannot give it that much now (lower --max-job-memory-mb "
                  "so that such jobs are refused at submit)",
                  static_cast<long long>(memory.spheres), std::ceil(memory.bytes / (1024.0 * 1024.0)));
    out.reason = text;
  } catch (const std::exception& e) {
    out.failed = true;
    out.reason = e.what();
  }
  return out;
}

}  // namespace chute::server
