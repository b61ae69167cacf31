#pragma once
/// On-line learning of a gait (issue 18): the group keeps moving while a learner changes the parameters of its
/// harmonic oscillators (Eq 4.1, the harmonic encoding of locomotion.hpp). No reset, no re-placement: each new
/// parameter set is blended in from the running one over locomotion.transition (the seed's §4.2 step 2), then
/// measured over a window; the reward is the honest horizontal distance of the centre of mass over that window,
/// scaled to metres per 20 s. A window in which an honesty check fires earns 0. docs/learning.md.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "modloco/locomotion.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

/// how the parameters are changed between windows
enum class LearnMethod {
  spsa,    ///< simultaneous-perturbation stochastic approximation (Spall 1992), two windows per iteration
  random,  ///< the seed's §4.2: every module perturbs its own parameters around the best; kept if better
};
const char* to_string(LearnMethod m);
/// "spsa" or "random"; throws std::invalid_argument otherwise
LearnMethod parse_learn_method(const std::string& s);

/// the from-rest check of a candidate best (docs/learning.md, "Confirmed from rest"): a window that passes its
/// on-line checks with a reward above the best is scored again as `modloco evaluate` scores a best.json (a fresh
/// placement of the group, settled from rest, locomotion.eval_time, every honesty check and the finer-step
/// re-runs) before it may become the best
enum class LearnVerify {
  off,      ///< no check: the best is the best honest window on-line (the files of earlier versions)
  best,     ///< only a window that passes from rest becomes the best (best.json); the learner climbs as before
  learner,  ///< as best, and a window that fails from rest also earns the learner 0, as an on-line check does
};
const char* to_string(LearnVerify v);
/// "off", "best" or "learner"; throws std::invalid_argument otherwise
LearnVerify parse_learn_verify(const std::string& s);

/// a change of the world while learning goes on (docs/learning.md, "Perturbations")
struct Perturbation {
  enum class Kind {
    none,
    freeze,  ///< module `module`'s joints hold the angles they had when it failed (a failed motor)
    slope,   ///< gravity tilted by `value` degrees about the world y axis: the ground falls along +x
    rough,   ///< a fixed field of small boxes of heights up to `value` (m) around the group (rough_field)
    heavy,   ///< module `module` gets `value` times its mass and inertia
  };
  Kind kind = Kind::none;
  int module = 0;    ///< freeze, heavy: the module it hits
  double value = 0;  ///< slope: tilt (deg); rough: the tallest box (m); heavy: mass factor (1)
  std::uint64_t seed = 0;  ///< rough: the field's stream
  // what the change found when it struck, so that a resumed group continues it exactly
  std::array<double, 2> frozen{0, 0};  ///< freeze: the joint targets held from then on (rad)
  Vec3 clear_centre{0, 0, 0};          ///< rough: no box within clear_radius of this point (the group then) (m)
  double clear_radius = 0;             ///< (m)
};
/// "freeze:M", "slope[:DEG]" (5 deg), "rough[:H]" (0.003 m), "heavy:M[:F]" (1.2); throws std::invalid_argument
/// naming what is wrong
Perturbation parse_perturbation(const std::string& text);
/// the text parse_perturbation reads back (the values as given, not what the change found)
std::string to_string(const Perturbation& p);
/// the boxes of the rough field within `radius` (m) of `centre` (centre and sizes, m): one in each 4 cm cell of an
/// endless grid, 2 cm square, its height uniform in [value/4, value] and its place jittered by up to 1 cm, all from
/// (seed, cell), so that the boxes of a cell are the same whichever windows build them; none within
/// p.clear_radius of p.clear_centre
std::vector<std::pair<Vec3, Vec3>> rough_field(const Perturbation& p, const Vec3& centre, double radius);

/// everything of a learning run that is not in the Scenario
struct LearnSettings {
  LearnMethod method = LearnMethod::spsa;
  std::uint64_t seed = 1;
  double window = 10;           ///< each parameter set is measured over this time after its blend (s)
  double reward_time = 20;      ///< rewards are distances scaled to this time, as off-line fitness is (s)
  double sigma = 0.1;           ///< random: standard deviation of a gene's step (share of its range, 1)
  double gain = 0.02;           ///< spsa a: gene step per unit of estimated gradient ((m / reward_time)^-1)
  double perturbation = 0.05;   ///< spsa c: every gene moves by +-c in a probe pair (share of its range, 1)
  double max_step = 0.05;       ///< spsa: no gene moves further than this in one iteration (share of its range, 1)
  /// finer-step re-runs of every window (h/2, ...); a window that would be the new best gets
  /// locomotion.step_checks of them, as off-line evaluation does
  int window_step_checks = 1;
  /// random: every `remeasure`-th window runs the current best point again (probe "again" in the log) and its
  /// reward becomes the mean of all its measurements, so that one lucky window cannot hold the search (0: never,
  /// as the seed's algorithm; else at least 2)
  int remeasure = 0;
  /// random: after this many windows without a new best point the search starts again from a fresh uniform point
  /// (probe "restart"; stream "learn-restart", index = the restart's number); best.json keeps the best so far
  /// (0: never)
  int restart = 0;
  /// the start point (and every restart's) draws each amplitude gene uniformly in [start_amplitude, 1] instead of
  /// [0, 1] (share of the range; 0: the whole range, as before); the search may then go anywhere
  double start_amplitude = 0;
  Perturbation perturb;          ///< the change of the world made once `perturb_at` is reached (none: never)
  double perturb_at = 0;         ///< simulated learning time after which the world is changed (s)
  /// the budget counts the finer-step re-runs' simulated time too, as the off-line optimisers' budget does (the
  /// demo's on-line stage); false: the group's own learning time only
  bool budget_counts_checks = false;
  /// the from-rest check of a candidate best; its simulated time is counted with the finer-step re-runs'
  /// (LearnResult::check_seconds, log.csv's checks_s), so --budget-counts-checks counts it too
  LearnVerify verify = LearnVerify::best;
  /// record windows for a replay (docs/learning.md, "Replay"): the first, every k-th (about kRecordedSamples over
  /// the budget) and the best so far, as segments of `record_file` in the run's folder
  bool record = false;
  std::string record_file = "trajectory.mlt";
  std::vector<int> record_ids;   ///< the module ids shown in the replay (default 0..n-1); display only
  /// a short check of the values (positive times, steps in (0, 1)); empty when fine, else "field: problem"
  std::string problem() const;
};

/// what one window measured
struct WindowResult {
  double distance = 0;     ///< horizontal distance of the centre of mass from the blend's end to the window's end (m)
  double reward = 0;       ///< distance scaled to reward_time, or 0 when a check fired (m per reward_time)
  std::string verdict;     ///< empty, or the check that fired (the sentences of evaluate_gait; "exploded: ...")
  bool restored = false;   ///< the world exploded and was put back to the window's start
  Evaluation measures;     ///< the honesty measures of the window (blend included); distance and fitness unused
  std::vector<Evaluation::FinerRun> finer;  ///< the finer-step re-runs that ran (distance 0: rejected there)
  double check_seconds = 0;  ///< simulated time of those re-runs (s)
};

/// a group that keeps moving: the physics of on-line learning. Parameters are harmonic genes in [0, 1].
class MovingGroup {
 public:
  /// everything needed to continue a moving group elsewhere
  struct Snapshot {
    WorldState world;                            ///< canonicalised (World::canonicalise)
    std::optional<std::vector<double>> running;  ///< the genes driving the joints; none: holding still
    double settled_height = 0;                   ///< the centre of mass's height after settling (m)
    double airborne = 0;                         ///< how long no box has touched the ground until now (s)
    /// closed loop (cpg.feedback_*): each oscillator's phase moved by the feedback so far (rad); empty in open loop
    std::vector<double> phase_offsets;
    Perturbation perturbation;  ///< the change of the world in force (Kind::none: none)
  };

  /// the stood group (group.hpp stand_group) settles for locomotion.settle holding its joints
  MovingGroup(const Scenario& s, const WorldState& group);
  /// continue bit for bit from a snapshot() of a group made from the same scenario and group
  MovingGroup(const Scenario& s, const WorldState& group, const Snapshot& from);
  ~MovingGroup();
  MovingGroup(const MovingGroup&) = delete;
  MovingGroup& operator=(const MovingGroup&) = delete;

  /// blend from the running controller to `genes` over locomotion.transition, then measure over `window` (s),
  /// rewards scaled to `reward_time` (s); `genes` drive the joints from then on. An exploded world is put back
  /// to the window's start and keeps its previous controller. A window that passes the other checks with a reward
  /// above locomotion.half_step_min is run again from its start at the step halved 1..`step_checks` times
  /// (max(step_checks, locomotion.step_checks) times when its reward is above `best`), as evaluate_gait does; a
  /// finer distance off by more than locomotion.half_step_tolerance earns 0.
  /// `watch` (optional) sees the window's full-step run (blend and measurement), not the finer-step re-runs.
  WindowResult run_window(const std::vector<double>& genes, double window, double reward_time, int step_checks,
                          double best = std::numeric_limits<double>::infinity(), GaitObserver* watch = nullptr);
  /// change the world from now on (the next window's start): see Perturbation. Throws std::invalid_argument for a
  /// module outside the group, a second perturbation, or rough ground on the fast model.
  void perturb(Perturbation p);
  /// the state now; canonicalises the world (as every window's start does)
  Snapshot snapshot();
  std::size_t genes() const;  ///< harmonic genes of the group
  const World& world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// after each window: its index (0, 1, ...), the simulated time at its end (s), its result and the best reward so far
struct LearnStep {
  std::uint64_t window = 0;
  double time = 0;
  double best = 0;
  const WindowResult* result = nullptr;
  double check_seconds = 0;  ///< simulated time of every finer-step re-run so far (s)
};

struct LearnResult {
  std::uint64_t windows = 0;      ///< windows run in all (earlier sessions included)
  double time = 0;                ///< simulated learning time (s)
  double best = 0;                ///< best window reward (m per reward_time)
  std::vector<double> best_genes; ///< the parameters that earned it
  std::vector<double> final_genes;///< the learner's parameters at the end (spsa: theta; random: the best)
  double check_seconds = 0;       ///< simulated time of the finer-step re-runs (s)
  bool finished = false;          ///< the budget is spent; false when `keep_going` stopped the run
  bool resumed = false;
};

/// learn for `budget` simulated seconds in `dir`: log.csv, best.json and final.json (harmonic genomes that
/// `modloco evaluate` re-scores), progress.png/.svg, and after every window an atomic checkpoint, so that a
/// run killed at any point and resumed (`resume`) writes exactly what an unbroken run writes. `group_source`
/// names the group file in the genomes' meta. `keep_going` runs after each window's files are written;
/// returning false stops there. Throws OutputDirError for a folder that cannot be used or resumed,
/// std::invalid_argument for bad settings.
LearnResult run_learning(const Scenario& s, const WorldState& group, const std::string& group_source,
                         const LearnSettings& settings, double budget, const std::filesystem::path& dir, bool resume,
                         const std::function<bool(const LearnStep&)>& keep_going = {});

}  // namespace modloco
