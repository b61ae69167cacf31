// The table of algorithms: names, options with defaults and ranges, and how each pagmo::algorithm is made.
#include "optim/registry.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/algorithms/de1220.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/pso_gen.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sea.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/batch_evaluators/member_bfe.hpp>
#include <pagmo/population.hpp>
#include <stdexcept>
#include <vector>

#include "modloco/optim/algorithms.hpp"
#include "modloco/rng.hpp"
#include "optim/bridge.hpp"
#include "optim/uda.hpp"

namespace modloco::optim::detail {

namespace {

std::string fmt(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

enum class Kind { real, integer, boolean, choice };

struct OptSpec {
  std::string key;
  Kind kind;
  std::string def;
  double min = 0, max = 0;           // real and integer: closed range
  std::vector<std::string> choices;  // choice
  std::string doc;
};

// parsed option values of one algorithm
class Values {
 public:
  double real(const std::string& k) const { return num_.at(k); }
  unsigned count(const std::string& k) const { return static_cast<unsigned>(num_.at(k)); }
  bool flag(const std::string& k) const { return num_.at(k) != 0; }
  const std::string& text(const std::string& k) const { return str_.at(k); }
  std::map<std::string, double> num_;
  std::map<std::string, std::string> str_;
};

using Maker = std::function<BuiltAlgorithm(const Values&, std::uint64_t seed, const Problem&)>;

struct AlgoSpec {
  std::string name;
  std::string summary;
  bool batched;
  std::vector<OptSpec> opts;
  Maker make;
};

unsigned seed32(std::uint64_t seed) {
  return static_cast<unsigned>(derive_seed(seed, 0, "algorithm") & 0xffffffffu);
}
std::uint64_t seed64(std::uint64_t seed) {
  return derive_seed(seed, 0, "algorithm");
}

// CMA-ES and xNES: the usual 4 + 3 ln D, at least pagmo's 5
std::size_t es_population(unsigned requested, std::size_t dim) {
  if (requested > 0) return requested;
  const auto auto_size = static_cast<std::size_t>(4 + std::floor(3 * std::log(static_cast<double>(dim))));
  return std::max<std::size_t>(5, auto_size);
}

OptSpec population(const std::string& def, double min, const std::string& doc) {
  return {"population", Kind::integer, def, min, 1e6, {}, doc};
}
OptSpec tol(const std::string& key) {
  return {key,
          Kind::real,
          "0",
          0,
          1e300,
          {},
          "pagmo's stopping tolerance; 0 never stops (runs are budget-driven)"};
}

std::vector<OptSpec> ga_options() {
  return {
      population("100", 2, "population size; seed: 100"),
      {"parents",
       Kind::integer,
       "30",
       2,
       1e6,
       {},
       "the best individuals children are bred from; seed: 30% (30)"},
      {"children", Kind::integer, "70", 1, 1e6, {}, "children per generation, <= population; seed: 70"},
      {"pc",
       Kind::real,
       "0.9",
       0,
       1,
       {},
       "probability a pair of parents is crossed over, else copied; seed: 0.9"},
      {"pm", Kind::real, "0.05", 0, 1, {}, "mutation probability (see mutation); seed: 0.05"},
      {"swap", Kind::real, "0.5", 0, 1, {}, "uniform crossover: chance each gene is exchanged; seed: 1/2"},
      {"mutation",
       Kind::choice,
       "one",
       0,
       0,
       {"one", "gene"},
       "one: with probability pm one random gene of a child is redrawn uniformly (the seed's reading); "
       "gene: every gene is, each with probability pm"},
  };
}

BuiltAlgorithm make_ga(const Values& v, std::uint64_t seed, const Problem&) {
  SteadyStateGa::Params p;
  p.parents = v.count("parents");
  p.children = v.count("children");
  p.pc = v.real("pc");
  p.pm = v.real("pm");
  p.swap = v.real("swap");
  p.mutate_every_gene = v.text("mutation") == "gene";
  const unsigned n = v.count("population");
  if (p.parents > n)
    throw std::invalid_argument("option 'parents' (" + std::to_string(p.parents) +
                                ") must not exceed 'population' (" + std::to_string(n) + ")");
  if (p.children > n)
    throw std::invalid_argument("option 'children' (" + std::to_string(p.children) +
                                ") must not exceed 'population' (" + std::to_string(n) + ")");
  return {pagmo::algorithm{SteadyStateGa(p, seed64(seed))}, n, false};
}

const std::vector<AlgoSpec>& table() {
  static const std::vector<AlgoSpec> t = [] {
    std::vector<AlgoSpec> a;
    a.push_back({"ga",
                 "the seed's steady-state GA (4.1.1): 70 children of the best 30 replace the worst if better",
                 true, ga_options(), make_ga});
    a.push_back({"ga-phase", "the same steady-state GA, for the phase-difference genome (4.1.2)", true,
                 ga_options(), make_ga});
    a.push_back(
        {"random",
         "local random search (4.2): each module draws Gaussian steps around the best, kept if better",
         true,
         {{"sigma",
           Kind::real,
           "0.1",
           1e-12,
           10,
           {},
           "standard deviation of a gene's step, as a share of its range; seed silent"},
          {"batch",
           Kind::integer,
           "1",
           1,
           1e6,
           {},
           "candidates drawn around the best per step, the best kept; seed: 1"},
          {"block_probability",
           Kind::real,
           "1",
           1e-12,
           1,
           {},
           "chance each block (module) draws new genes in a candidate; seed: every module (1)"}},
         [](const Values& v, std::uint64_t seed, const Problem& p) {
           RandomSearch::Params rp;
           rp.sigma = v.real("sigma");
           rp.batch = v.count("batch");
           rp.block_probability = v.real("block_probability");
           return BuiltAlgorithm{pagmo::algorithm{RandomSearch(rp, p.blocks, seed64(seed))}, 1, false};
         }});
    a.push_back(
        {"sa",
         "Boltzmann annealing (4.3): Gaussian proposals of variance T, h = 1/(1+exp(dE/T)), T = T0/ln k",
         false,
         {{"t0", Kind::real, "0.022", 1e-300, 1e300, {}, "T0 of T(k) = T0 / ln k; seed: 0.022"},
          {"per_level", Kind::integer, "25", 1, 1e9, {}, "evaluations per temperature level k; seed: 25"},
          {"k0", Kind::integer, "2", 2, 1e15, {}, "first k (ln 1 = 0); seed silent"},
          {"step_scale",
           Kind::real,
           "1",
           1e-12,
           1e6,
           {},
           "proposal standard deviation = step_scale * sqrt(T) * gene range; seed: 1"}},
         [](const Values& v, std::uint64_t seed, const Problem&) {
           BoltzmannAnnealing::Params bp;
           bp.t0 = v.real("t0");
           bp.per_level = v.count("per_level");
           bp.k0 = static_cast<std::uint64_t>(v.real("k0"));
           bp.step_scale = v.real("step_scale");
           return BuiltAlgorithm{pagmo::algorithm{BoltzmannAnnealing(bp, seed64(seed))}, 1, false};
         }});
    const std::vector<OptSpec> cmaes_opts = {
        population("0", 0, "lambda; 0: 4 + floor(3 ln D), at least 5"),
        {"sigma0", Kind::real, "0.25", 1e-12, 1e6, {}, "initial step size, as a share of the box width"},
        {"cc", Kind::real, "-1", -1, 1, {}, "evolution path time constant; -1: pagmo's automatic value"},
        {"cs", Kind::real, "-1", -1, 1, {}, "step-size path time constant; -1: automatic"},
        {"c1", Kind::real, "-1", -1, 1, {}, "rank-one learning rate; -1: automatic"},
        {"cmu", Kind::real, "-1", -1, 1, {}, "rank-mu learning rate; -1: automatic"},
        {"force_bounds",
         Kind::boolean,
         "true",
         0,
         1,
         {},
         "clip samples into the box (the genomes are normalised)"},
        tol("ftol"),
        tol("xtol")};
    const Maker make_cmaes = [](const Values& v, std::uint64_t seed, const Problem& p) {
      pagmo::cmaes c(1, v.real("cc"), v.real("cs"), v.real("c1"), v.real("cmu"), v.real("sigma0"),
                     v.real("ftol"), v.real("xtol"), true, v.flag("force_bounds"), seed32(seed));
      return BuiltAlgorithm{pagmo::algorithm{c}, es_population(v.count("population"), p.dimension()), true};
    };
    a.push_back({"cmaes", "pagmo's CMA-ES (memory on, one generation per step): the modern reference", true,
                 cmaes_opts, make_cmaes});
    a.push_back({"pagmo:cmaes", "the same as cmaes", true, cmaes_opts, make_cmaes});
    a.push_back(
        {"pagmo:xnes",
         "pagmo's exponential natural evolution strategy (memory on)",
         true,
         {population("0", 0, "lambda; 0: 4 + floor(3 ln D), at least 5"),
          {"sigma0", Kind::real, "0.25", 1e-12, 1, {}, "initial search width, as a share of the box width"},
          {"eta_mu", Kind::real, "-1", -1, 1, {}, "mean learning rate; -1: automatic"},
          {"eta_sigma", Kind::real, "-1", -1, 1, {}, "step-size learning rate; -1: automatic"},
          {"eta_b", Kind::real, "-1", -1, 1, {}, "covariance learning rate; -1: automatic"},
          {"force_bounds", Kind::boolean, "true", 0, 1, {}, "clip samples into the box"},
          tol("ftol"),
          tol("xtol")},
         [](const Values& v, std::uint64_t seed, const Problem& p) {
           pagmo::xnes x(1, v.real("eta_mu"), v.real("eta_sigma"), v.real("eta_b"), v.real("sigma0"),
                         v.real("ftol"), v.real("xtol"), true, v.flag("force_bounds"), seed32(seed));
           return BuiltAlgorithm{pagmo::algorithm{x}, es_population(v.count("population"), p.dimension()),
                                 true};
         }});
    a.push_back(
        {"pagmo:de",
         "pagmo's differential evolution",
         true,
         {population("20", 5, "population size, at least 5"),
          {"F", Kind::real, "0.8", 0, 1, {}, "weight coefficient"},
          {"CR", Kind::real, "0.9", 0, 1, {}, "crossover probability"},
          {"variant", Kind::integer, "2", 1, 10, {}, "mutation variant (pagmo's 1..10; 2: rand/1/exp)"},
          tol("ftol"),
          tol("xtol")},
         [](const Values& v, std::uint64_t seed, const Problem&) {
           pagmo::de d(1, v.real("F"), v.real("CR"), v.count("variant"), v.real("ftol"), v.real("xtol"),
                       seed32(seed));
           return BuiltAlgorithm{pagmo::algorithm{d}, v.count("population"), true};
         }});
    a.push_back({"pagmo:sade",
                 "pagmo's self-adaptive differential evolution (jDE / iDE, memory on)",
                 true,
                 {population("20", 7, "population size, at least 7"),
                  {"variant", Kind::integer, "2", 1, 18, {}, "mutation variant (pagmo's 1..18)"},
                  {"variant_adptv", Kind::integer, "1", 1, 2, {}, "1: jDE, 2: iDE"},
                  tol("ftol"),
                  tol("xtol")},
                 [](const Values& v, std::uint64_t seed, const Problem&) {
                   pagmo::sade s(1, v.count("variant"), v.count("variant_adptv"), v.real("ftol"),
                                 v.real("xtol"), true, seed32(seed));
                   return BuiltAlgorithm{pagmo::algorithm{s}, v.count("population"), true};
                 }});
    a.push_back({"pagmo:de1220",
                 "pagmo's DE with self-adaptive variant choice (memory on)",
                 true,
                 {population("20", 7, "population size, at least 7"),
                  {"variant_adptv", Kind::integer, "1", 1, 2, {}, "1: jDE, 2: iDE"},
                  tol("ftol"),
                  tol("xtol")},
                 [](const Values& v, std::uint64_t seed, const Problem&) {
                   pagmo::de1220 d(1, pagmo::de1220_statics<void>::allowed_variants, v.count("variant_adptv"),
                                   v.real("ftol"), v.real("xtol"), true, seed32(seed));
                   return BuiltAlgorithm{pagmo::algorithm{d}, v.count("population"), true};
                 }});
    const std::vector<OptSpec> pso_opts = {
        population("20", 2, "swarm size"),
        {"omega", Kind::real, "0.7298", 0, 1, {}, "inertia weight (or constriction factor)"},
        {"eta1", Kind::real, "2.05", 0, 4, {}, "social component"},
        {"eta2", Kind::real, "2.05", 0, 4, {}, "cognitive component"},
        {"max_vel", Kind::real, "0.5", 1e-12, 1, {}, "largest velocity, as a share of the box width"},
        {"variant", Kind::integer, "5", 1, 6, {}, "pagmo's variant 1..6"},
        {"neighb_type", Kind::integer, "2", 1, 4, {}, "1 gbest, 2 lbest, 3 Von Neumann, 4 adaptive random"},
        {"neighb_param", Kind::integer, "4", 1, 1e6, {}, "neighbourhood parameter"}};
    a.push_back({"pagmo:pso", "pagmo's particle swarm (memory on; one particle evaluated at a time)", false,
                 pso_opts, [](const Values& v, std::uint64_t seed, const Problem&) {
                   pagmo::pso s(1, v.real("omega"), v.real("eta1"), v.real("eta2"), v.real("max_vel"),
                                v.count("variant"), v.count("neighb_type"), v.count("neighb_param"), true,
                                seed32(seed));
                   return BuiltAlgorithm{pagmo::algorithm{s}, v.count("population"), false};
                 }});
    a.push_back({"pagmo:pso_gen", "pagmo's generational particle swarm (memory on, batch evaluated)", true,
                 pso_opts, [](const Values& v, std::uint64_t seed, const Problem&) {
                   pagmo::pso_gen s(1, v.real("omega"), v.real("eta1"), v.real("eta2"), v.real("max_vel"),
                                    v.count("variant"), v.count("neighb_type"), v.count("neighb_param"), true,
                                    seed32(seed));
                   s.set_bfe(pagmo::bfe{pagmo::member_bfe{}});
                   return BuiltAlgorithm{pagmo::algorithm{s}, v.count("population"), false};
                 }});
    a.push_back(
        {"pagmo:sga",
         "pagmo's simple generational GA",
         true,
         {population("20", 2, "population size"),
          {"cr", Kind::real, "0.9", 0, 1, {}, "crossover probability"},
          {"eta_c", Kind::real, "1", 1, 100, {}, "sbx distribution index"},
          {"m", Kind::real, "0.02", 0, 1, {}, "mutation probability"},
          {"param_m", Kind::real, "1", 0, 100, {}, "mutation parameter (polynomial index, gaussian width)"},
          {"param_s", Kind::integer, "2", 1, 1e6, {}, "tournament size or truncation count"},
          {"crossover",
           Kind::choice,
           "exponential",
           0,
           0,
           {"exponential", "binomial", "single", "sbx"},
           "crossover"},
          {"mutation", Kind::choice, "polynomial", 0, 0, {"gaussian", "polynomial", "uniform"}, "mutation"},
          {"selection", Kind::choice, "tournament", 0, 0, {"tournament", "truncated"}, "selection"}},
         [](const Values& v, std::uint64_t seed, const Problem&) {
           pagmo::sga s(1, v.real("cr"), v.real("eta_c"), v.real("m"), v.real("param_m"), v.count("param_s"),
                        v.text("crossover"), v.text("mutation"), v.text("selection"), seed32(seed));
           return BuiltAlgorithm{pagmo::algorithm{s}, v.count("population"), true};
         }});
    a.push_back(
        {"pagmo:sea",
         "pagmo's simple (N+1) evolutionary algorithm: one child a step",
         false,
         {population("20", 2, "population size")},
         [](const Values& v, std::uint64_t seed, const Problem&) {
           return BuiltAlgorithm{pagmo::algorithm{pagmo::sea(1, seed32(seed))}, v.count("population"), false};
         }});
    return a;
  }();
  return t;
}

const AlgoSpec& find_spec(const std::string& name) {
  for (const auto& s : table())
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : table()) known += (known.empty() ? "" : ", ") + s.name;
  throw std::invalid_argument("optim: unknown algorithm '" + name + "' (known: " + known + ")");
}

bool parse_real(const std::string& s, double& v) {
  const char* b = s.data();
  const char* e = b + s.size();
  auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e && std::isfinite(v);
}

// parse every option (defaults for the missing ones), refusing unknown keys and bad values
Values parse(const AlgoSpec& spec, const Options& given) {
  const std::string who = "optim: algorithm '" + spec.name + "': ";
  for (const auto& [k, val] : given) {
    bool known = false;
    for (const auto& o : spec.opts) known = known || o.key == k;
    if (!known) {
      std::string list;
      for (const auto& o : spec.opts) list += (list.empty() ? "" : ", ") + o.key;
      throw std::invalid_argument(who + "no option '" + k + "' (" +
                                  (list.empty() ? std::string("it takes none") : "its options: " + list) +
                                  ")");
    }
  }
  Values out;
  for (const auto& o : spec.opts) {
    auto it = given.find(o.key);
    const std::string text = it == given.end() ? o.def : it->second;
    const std::string bad = who + "option '" + o.key + "' = '" + text + "' ";
    switch (o.kind) {
      case Kind::real:
      case Kind::integer: {
        double v = 0;
        if (!parse_real(text, v)) throw std::invalid_argument(bad + "is not a finite number");
        if (o.kind == Kind::integer && v != std::floor(v))
          throw std::invalid_argument(bad + "is not a whole number");
        if (v < o.min || v > o.max)
          throw std::invalid_argument(bad + "is out of range [" + fmt(o.min) + ", " + fmt(o.max) + "]");
        out.num_[o.key] = v;
        break;
      }
      case Kind::boolean:
        if (text == "true" || text == "1")
          out.num_[o.key] = 1;
        else if (text == "false" || text == "0")
          out.num_[o.key] = 0;
        else
          throw std::invalid_argument(bad + "is not true or false");
        break;
      case Kind::choice: {
        bool ok = false;
        std::string list;
        for (const auto& c : o.choices) {
          ok = ok || c == text;
          list += (list.empty() ? "" : ", ") + c;
        }
        if (!ok) throw std::invalid_argument(bad + "is not one of " + list);
        out.str_[o.key] = text;
        break;
      }
    }
  }
  return out;
}

// pagmo's messages carry function/where/what lines: keep the what
std::string pagmo_what(const std::string& m) {
  const auto p = m.find("what: ");
  std::string s = p == std::string::npos ? m : m.substr(p + 6);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

BuiltAlgorithm build_algorithm(const std::string& name, const Options& options, std::uint64_t seed,
                               const Problem& problem) {
  const AlgoSpec& spec = find_spec(name);
  const Values v = parse(spec, options);
  BuiltAlgorithm b;
  try {
    b = spec.make(v, seed, problem);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("optim: algorithm '" + name + "': " + pagmo_what(e.what()));
  }
  // a dry run on a free problem: population size and anything else pagmo checks in evolve
  try {
    pagmo::population pop(pagmo::problem{NullProblem(problem.lower, problem.upper)}, b.population, 1u);
    pagmo::algorithm trial = b.algo;
    trial.evolve(pop);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("optim: algorithm '" + name + "' refused its settings (population " +
                                std::to_string(b.population) + ", dimension " +
                                std::to_string(problem.dimension()) + "): " + pagmo_what(e.what()));
  }
  return b;
}

Options effective_options(const std::string& name, const Options& options) {
  const AlgoSpec& spec = find_spec(name);
  const Values v = parse(spec, options);
  Options out;
  for (const auto& o : spec.opts) {
    if (o.kind == Kind::choice)
      out[o.key] = v.str_.at(o.key);
    else if (o.kind == Kind::boolean)
      out[o.key] = v.flag(o.key) ? "true" : "false";
    else
      out[o.key] = fmt(v.num_.at(o.key));
  }
  return out;
}

}  // namespace modloco::optim::detail

namespace modloco::optim {

const std::vector<AlgorithmInfo>& algorithms() {
  static const std::vector<AlgorithmInfo> list = [] {
    std::vector<AlgorithmInfo> l;
    for (const auto& s : detail::table()) {
      AlgorithmInfo a{s.name, s.summary, s.batched, {}};
      for (const auto& o : s.opts) {
        std::string range;
        if (o.kind == detail::Kind::real || o.kind == detail::Kind::integer)
          range = " [" + detail::fmt(o.min) + ", " + detail::fmt(o.max) + "]";
        a.options.push_back({o.key, o.def, o.doc + range});
      }
      l.push_back(std::move(a));
    }
    return l;
  }();
  return list;
}

}  // namespace modloco::optim
