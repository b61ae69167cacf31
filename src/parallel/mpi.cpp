// MPI master and workers. Rank 0 hands out one task at a time per free worker slot (runs differ in length);
// each worker rank runs its tasks in forked children, so a crashing task is reported, not fatal. Every
// message is sent with MPI_Isend: a master sending a task and a worker sending a result to each other at the
// same moment must not wait on each other.
#include <time.h>

#include <cstdlib>
#include <cstring>
#include <list>
#include <stdexcept>

#include "modloco/parallel.hpp"

#if MODLOCO_HAVE_MPI
// the C interface only: the C++ bindings are deprecated and warn
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace modloco {

bool MpiSession::launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

#if !MODLOCO_HAVE_MPI

bool MpiSession::available() {
  return false;
}
MpiSession::MpiSession() {
  throw std::runtime_error(
      "this modloco was built without MPI (install libopenmpi-dev and rebuild); use --jobs N for local "
      "workers");
}
MpiSession::~MpiSession() = default;
int MpiSession::serve(const FarmWork&, unsigned) {
  return 1;
}
std::unique_ptr<FarmBackend> MpiSession::workers(unsigned) {
  return nullptr;
}
void MpiSession::stop_workers() {}
void MpiSession::abort(int code) {
  std::_Exit(code);
}

#else

namespace {

constexpr int kTagTask = 1;
constexpr int kTagStop = 2;
constexpr int kTagResult = 3;

void nap_ms(int ms) {
  timespec ts{0, static_cast<long>(ms) * 1000000L};
  ::nanosleep(&ts, nullptr);
}

// sends in flight, each with the buffer it must keep alive
class Sends {
 public:
  void send(std::string data, int dest, int tag) {
    items_.push_back({std::move(data), MPI_REQUEST_NULL});
    auto& it = items_.back();
    MPI_Isend(it.data.data(), static_cast<int>(it.data.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD, &it.req);
  }
  void test() {
    for (auto it = items_.begin(); it != items_.end();) {
      int done = 0;
      MPI_Test(&it->req, &done, MPI_STATUS_IGNORE);
      it = done ? items_.erase(it) : std::next(it);
    }
  }
  void wait_all() {
    for (auto& it : items_) MPI_Wait(&it.req, MPI_STATUS_IGNORE);
    items_.clear();
  }

 private:
  struct Item {
    std::string data;
    MPI_Request req;
  };
  std::list<Item> items_;  // a list: Isend holds pointers into the strings
};

std::string recv_bytes(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_BYTE, &count);
  std::string buf(static_cast<std::size_t>(count), '\0');
  MPI_Recv(buf.data(), count, MPI_BYTE, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return buf;
}

// task: id (8 bytes) + input. result: id (8) + ok (1) + where length (4) + where + output
std::string encode_task(const FarmTask& t) {
  std::string m(8, '\0');
  std::memcpy(m.data(), &t.id, 8);
  return m + t.input;
}

std::string encode_result(const FarmResult& r) {
  std::string m(13, '\0');
  std::memcpy(m.data(), &r.id, 8);
  m[8] = r.ok ? 1 : 0;
  const auto wl = static_cast<std::uint32_t>(r.where.size());
  std::memcpy(m.data() + 9, &wl, 4);
  return m + r.where + r.output;
}

FarmResult decode_result(const std::string& m, int from) {
  FarmResult r;
  if (m.size() < 13) return {0, false, "damaged reply", "rank " + std::to_string(from)};
  std::memcpy(&r.id, m.data(), 8);
  r.ok = m[8] != 0;
  std::uint32_t wl = 0;
  std::memcpy(&wl, m.data() + 9, 4);
  r.where = m.substr(13, wl);
  r.output = m.substr(13 + wl);
  return r;
}

class MpiBackend final : public FarmBackend {
 public:
  MpiBackend(int size, unsigned jobs) : jobs_(jobs), busy_(static_cast<std::size_t>(size)) {}
  ~MpiBackend() override { sends_.test(); }

  std::size_t capacity() const override { return (busy_.size() - 1) * jobs_; }
  std::size_t free() const override { return capacity() - running(); }
  std::size_t running() const override {
    std::size_t n = 0;
    for (const auto& b : busy_) n += b.size();
    return n;
  }
  std::vector<std::uint64_t> in_flight() const override {
    std::vector<std::uint64_t> v;
    for (const auto& b : busy_) v.insert(v.end(), b.begin(), b.end());
    return v;
  }

  void start(const FarmTask& t) override {
    std::size_t best = 0;
    for (std::size_t r = 1; r < busy_.size(); ++r)
      if (busy_[r].size() < jobs_ && (best == 0 || busy_[r].size() < busy_[best].size())) best = r;
    if (best == 0) throw std::logic_error("farm: start() with no free MPI slot");
    busy_[best].push_back(t.id);
    sends_.send(encode_task(t), static_cast<int>(best), kTagTask);
  }

  std::vector<FarmResult> poll(int timeout_ms) override {
    std::vector<FarmResult> out;
    for (int waited = 0;; waited += 2) {
      sends_.test();
      for (;;) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &st);
        if (!flag) break;
        FarmResult r = decode_result(recv_bytes(st), st.MPI_SOURCE);
        auto& b = busy_[static_cast<std::size_t>(st.MPI_SOURCE)];
        for (auto it = b.begin(); it != b.end(); ++it)
          if (*it == r.id) {
            b.erase(it);
            break;
          }
        out.push_back(std::move(r));
      }
      if (!out.empty() || waited >= timeout_ms) return out;
      nap_ms(2);
    }
  }

  std::vector<FarmResult> cancel() override {
    std::vector<FarmResult> out;
    for (std::size_t r = 1; r < busy_.size(); ++r)
      for (auto id : busy_[r])
        out.push_back(
            {id, false, "interrupted while on MPI rank " + std::to_string(r), "rank " + std::to_string(r)});
    for (auto& b : busy_) b.clear();
    return out;
  }

 private:
  unsigned jobs_;
  std::vector<std::vector<std::uint64_t> > busy_;  // task ids in flight, by rank
  Sends sends_;
};

}  // namespace

bool MpiSession::available() {
  return true;
}

MpiSession::MpiSession() {
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  if (rank_ == 0) stop_workers();
  MPI_Finalize();
}

void MpiSession::stop_workers() {
  if (stopped_ || rank_ != 0) return;
  stopped_ = true;
  for (int r = 1; r < size_; ++r) MPI_Send(nullptr, 0, MPI_BYTE, r, kTagStop, MPI_COMM_WORLD);
}

void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

std::unique_ptr<FarmBackend> MpiSession::workers(unsigned jobs) {
  if (rank_ != 0) throw std::logic_error("farm: only rank 0 hands out work");
  if (jobs == 0) throw std::invalid_argument("farm: jobs must be at least 1");
  return std::make_unique<MpiBackend>(size_, jobs);
}

int MpiSession::serve(const FarmWork& work, unsigned jobs) {
  auto local = make_process_backend(work, jobs);
  const std::string me = "rank " + std::to_string(rank_) + " ";
  Sends sends;
  std::list<FarmTask> waiting;  // never used unless the master sends more than `jobs` at once
  for (;;) {
    bool got = false;
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      got = true;
      const std::string m = recv_bytes(st);
      if (st.MPI_TAG == kTagStop) {
        local->cancel();
        sends.wait_all();
        return 0;
      }
      if (st.MPI_TAG != kTagTask || m.size() < 8) continue;
      FarmTask t;
      std::memcpy(&t.id, m.data(), 8);
      t.input = m.substr(8);
      waiting.push_back(std::move(t));
    }
    while (!waiting.empty() && local->free() > 0) {
      local->start(waiting.front());
      waiting.pop_front();
    }
    for (auto& r : local->poll(got ? 0 : (local->running() ? 20 : 0))) {
      r.where = me + r.where;
      sends.send(encode_result(r), 0, kTagResult);
    }
    sends.test();
    if (local->running() == 0 && !got) nap_ms(2);
  }
}

#endif

}  // namespace modloco
