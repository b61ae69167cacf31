#pragma once
/// Running work in parallel, below every experiment that does: a small task farm that knows nothing of what it
/// runs (a task is an id and some input bytes, a worker turns the input into output bytes), its backends
/// (local worker processes, one fork per task, and the other ranks of an MPI session), the MPI session itself,
/// and a pool of long-lived worker processes. Sweeps hand the farm runs; the optimisers' MPI evaluator hands it
/// candidates, and their process evaluator hands candidates to the pool.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace modloco {

/// turns a task's input into its output; runs in a forked child process, so it may crash without taking
/// the caller down; throwing reports the task as failed with the exception's message
using FarmWork = std::function<std::string(const std::string& input)>;

struct FarmTask {
  std::uint64_t id = 0;
  std::string input;
};

struct FarmResult {
  std::uint64_t id = 0;
  bool ok = false;
  std::string output;  ///< the work's output, or why the task was lost
  std::string where;   ///< "host pid 123" or "rank 2 host pid 123"
};

/// where tasks can run: up to capacity() at once; start() must only be called while free() > 0
class FarmBackend {
 public:
  virtual ~FarmBackend() = default;
  virtual std::size_t free() const = 0;
  virtual std::size_t capacity() const = 0;
  virtual void start(const FarmTask& t) = 0;
  /// finished tasks, waiting up to `timeout_ms` for the first
  virtual std::vector<FarmResult> poll(int timeout_ms) = 0;
  virtual std::size_t running() const = 0;
  /// ids in flight (for messages)
  virtual std::vector<std::uint64_t> in_flight() const = 0;
  /// give up the tasks in flight (local ones are killed); returns them as lost
  virtual std::vector<FarmResult> cancel() = 0;
};

struct FarmOutcome {
  std::vector<FarmResult> lost;  ///< lost, failed or (when interrupted) cancelled tasks
  bool interrupted = false;      ///< `stop` said so
  std::size_t not_started = 0;   ///< tasks never handed out
};

/// `jobs` concurrent child processes, one fork per task (each task starts from the same parent state)
std::unique_ptr<FarmBackend> make_process_backend(const FarmWork& work, unsigned jobs);

/// schedules tasks in the order given over several backends, handing each free slot the next task;
/// `on_result` sees each successful result in completion order. After the first lost task no new task is
/// started and the ones in flight are finished. `stop` (when given) is polled: true cancels what is in flight
/// and returns.
FarmOutcome run_farm(const std::vector<FarmTask>& tasks, const std::vector<FarmBackend*>& backends,
                     const std::function<void(const FarmResult&)>& on_result,
                     const std::function<bool()>& stop = {});

/// MPI, when this program was started by mpirun/srun and built with MPI
class MpiSession {
 public:
  /// true when the environment says we were launched as one of several MPI ranks (OMPI_COMM_WORLD_SIZE,
  /// PMIX_RANK, PMI_SIZE)
  static bool launched();
  /// whether this build has MPI at all
  static bool available();
  /// MPI_Init; throws std::runtime_error when not available
  MpiSession();
  /// tells every worker to stop (if not yet told) and calls MPI_Finalize
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// on a worker rank: run tasks the master sends (up to `jobs` at once, each in a forked child) until told
  /// to stop; returns the exit code
  int serve(const FarmWork& work, unsigned jobs);
  /// on the master: the other ranks as one backend, `jobs` slots each
  std::unique_ptr<FarmBackend> workers(unsigned jobs);
  /// on the master: tell every worker to stop now (also done by the destructor)
  void stop_workers();
  /// end every rank now with `code` (after an interruption, when workers may still be busy)
  [[noreturn]] void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
  bool stopped_ = false;
};

/// `jobs` long-lived worker processes forked when the pool is made, so that each starts from the caller's memory
/// as it was then (build what the work needs first). Each worker serves one request at a time over its own Unix
/// socket, the bytes going both ways unchanged. Workers ignore SIGINT/SIGTERM (the caller decides when to stop)
/// and die with the caller; a worker that dies breaks the pool. Not thread-safe: use it from one thread.
class ProcessPool {
 public:
  /// turns a request into its reply, in a worker; throwing sends the exception's message back as a failure
  using Work = std::function<std::string(const std::string& request)>;
  /// messages read "<who>: worker process 1 (pid 123) killed by signal 9 (Killed) while <doing> <item>",
  /// where <item> is what `run`'s `name` says of the request (e.g. "optim", "evaluating", "candidate 3 of 8").
  /// Throws std::runtime_error when a socket or a worker cannot be made (the workers made so far are killed).
  ProcessPool(Work work, unsigned jobs, std::string who, std::string doing, std::string item);
  /// idle workers exit when their socket closes; a worker still running a request (after an error) is killed
  ~ProcessPool();
  ProcessPool(const ProcessPool&) = delete;
  ProcessPool& operator=(const ProcessPool&) = delete;

  unsigned size() const;
  /// process ids of the workers
  std::vector<int> pids() const;
  /// a worker died or broke the protocol: the pool cannot be used again
  bool broken() const;
  /// hand every request to the next free worker; `accept(i, reply)` sees each successful reply in completion
  /// order (it may move from it) and returns "" to go on, or a message to stop handing out requests. After the first failure (a worker that
  /// died, a failed work, a message from `accept`) the requests in flight are drained and the first message is
  /// returned; "" when every request was accepted. `name(i)` names request i in messages ("candidate 3 of 8").
  std::string run(const std::vector<std::string>& requests,
                  const std::function<std::string(std::size_t index, std::string& reply)>& accept,
                  const std::function<std::string(std::size_t index)>& name);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace modloco
