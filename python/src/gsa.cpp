// tcpfinger.sobol, tcpfinger.morris and their sample/analyze halves (docs/python.md): the global
// sensitivity estimators of analysis/gsa.hpp for any Python function on a box.

#include <fmt/format.h>

#include <limits>
#include <string>
#include <vector>

#include "common.hpp"
#include "tcpfinger/analysis/gsa.hpp"
#include "tcpfinger/io/csv.hpp"

namespace tcpfinger::python {

namespace {

// the box: a sequence of (low, high) pairs, or a mapping {name: (low, high)} whose keys name the
// inputs; names= given explicitly wins
struct Box {
  std::vector<std::string> names;
  std::vector<double> low, high;
};

Box ReadBounds(py::handle bounds, py::handle names, const std::string& what) {
  if (bounds.is_none() || py::isinstance<py::str>(bounds))
    throw py::type_error(
        fmt::format("{}: bounds: expected a sequence of (low, high) pairs or a "
                    "dict {{name: (low, high)}}, got {}",
                    what, TypeName(bounds)));
  Box box;
  std::vector<py::object> pairs;
  if (py::isinstance<py::dict>(bounds)) {
    for (auto item : py::reinterpret_borrow<py::dict>(bounds)) {
      box.names.push_back(Text(item.first, what + ": a bounds key"));
      pairs.push_back(py::reinterpret_borrow<py::object>(item.second));
    }
  } else {
    if (!py::isinstance<py::sequence>(bounds) && !py::isinstance<py::array>(bounds))
      throw py::type_error(fmt::format(
          "{}: bounds: expected a sequence of (low, high) pairs, got {}", what, TypeName(bounds)));
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(bounds);
    if (seq.size() > static_cast<std::size_t>(gsa::kMaxInputs))
      throw InputError(fmt::format("{}: bounds: {} parameters: expected 1 to {}", what, seq.size(),
                                   gsa::kMaxInputs));
    for (std::size_t i = 0; i < seq.size(); ++i) {
      pairs.push_back(seq[i]);
      box.names.push_back("x" + std::to_string(i + 1));
    }
  }
  if (pairs.empty() || pairs.size() > static_cast<std::size_t>(gsa::kMaxInputs))
    throw InputError(fmt::format("{}: bounds: {} parameters: expected 1 to {}", what, pairs.size(),
                                 gsa::kMaxInputs));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::string where = fmt::format("{}: bounds of {}", what, box.names[i]);
    const std::vector<double> p =
        Doubles(pairs[i], fmt::format("bounds of {}", box.names[i]), what, 3);
    if (p.size() != 2)
      throw InputError(fmt::format("{}: expected (low, high), got {} numbers", where, p.size()));
    if (!(p[0] < p[1]))
      throw InputError(fmt::format("{}: [{}, {}]: expected low < high", where, FormatNumber(p[0]),
                                   FormatNumber(p[1])));
    box.low.push_back(p[0]);
    box.high.push_back(p[1]);
  }
  if (!names.is_none()) {
    if (py::isinstance<py::str>(names) || !py::isinstance<py::sequence>(names))
      throw py::type_error(
          fmt::format("{}: names: expected a sequence of strings, got {}", what, TypeName(names)));
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(names);
    if (seq.size() != box.low.size())
      throw InputError(
          fmt::format("{}: names: {} names for {} parameters", what, seq.size(), box.low.size()));
    for (std::size_t i = 0; i < seq.size(); ++i) box.names[i] = Text(seq[i], what + ": a name");
  }
  return box;
}

std::uint64_t Seed(py::handle seed) {
  return static_cast<std::uint64_t>(
      Integer(seed, "seed", 0, std::numeric_limits<long>::max(), "an integer >= 0"));
}

int Bootstrap(py::handle b) {
  return static_cast<int>(Integer(b, "bootstrap", 0, gsa::kMaxBootstrap,
                                  fmt::format("0 (no intervals) to {}", gsa::kMaxBootstrap)));
}

py::array_t<double> Points(const gsa::Design& d) {
  py::array_t<double> a({static_cast<py::ssize_t>(d.rows), static_cast<py::ssize_t>(d.columns)});
  std::copy(d.points.begin(), d.points.end(), a.mutable_data());
  return a;
}

// f at every row: f(x) per row (x a 1-D array), or with `vectorized` f(X) once for all rows
std::vector<double> EvaluateAll(py::handle func, const gsa::Design& x, bool vectorized,
                                const std::string& what) {
  if (!PyCallable_Check(func.ptr()))
    throw py::type_error(
        fmt::format("{}: func: expected a function, got {}", what, TypeName(func)));
  if (vectorized) {
    const py::object out = py::reinterpret_borrow<py::object>(func)(Points(x));
    const std::vector<double> y =
        Doubles(out, "func(X)'s values", what, static_cast<std::size_t>(x.rows), false);
    if (y.size() != static_cast<std::size_t>(x.rows))
      throw InputError(
          fmt::format("{}: func(X) returned {} values for {} rows: expected one per row", what,
                      y.size(), x.rows));
    return y;
  }
  std::vector<double> y(x.rows);
  for (int r = 0; r < x.rows; ++r) {
    py::array_t<double> row(static_cast<py::ssize_t>(x.columns));
    std::copy_n(x.points.data() + static_cast<std::size_t>(r) * x.columns, x.columns,
                row.mutable_data());
    const py::object v = py::reinterpret_borrow<py::object>(func)(row);
    y[r] = Number(v, fmt::format("{}: func's value at run {}", what, r));
  }
  return y;
}

py::array_t<double> Field(const std::vector<gsa::Estimate>& e, double gsa::Estimate::*f) {
  std::vector<double> v;
  for (const auto& x : e) v.push_back(x.*f);
  return ToArray(v);
}

py::list Ranking(const Box& box, const std::vector<gsa::Estimate>& key) {
  std::vector<double> k;
  for (const auto& e : key) k.push_back(e.value);
  py::list out;
  for (int i : gsa::RankDescending(k)) out.append(box.names[i]);
  return out;
}

py::dict SobolDict(const Box& box, const gsa::SobolDesign& d, const gsa::SobolIndices& s) {
  py::dict out;
  out["names"] = box.names;
  out["S1"] = Field(s.first, &gsa::Estimate::value);
  out["S1_low"] = Field(s.first, &gsa::Estimate::low);
  out["S1_high"] = Field(s.first, &gsa::Estimate::high);
  out["ST"] = Field(s.total, &gsa::Estimate::value);
  out["ST_low"] = Field(s.total, &gsa::Estimate::low);
  out["ST_high"] = Field(s.total, &gsa::Estimate::high);
  if (d.second_order) {
    const py::ssize_t D = d.inputs;
    for (const auto& [key, f] :
         {std::pair{"S2", &gsa::Estimate::value}, std::pair{"S2_low", &gsa::Estimate::low},
          std::pair{"S2_high", &gsa::Estimate::high}}) {
      py::array_t<double> m({D, D});
      for (std::size_t k = 0; k < s.second.size(); ++k) m.mutable_data()[k] = s.second[k].*f;
      out[key] = m;
    }
  }
  out["mean"] = s.mean;
  out["variance"] = s.variance;
  out["evaluations"] = gsa::SaltelliRows(d);
  out["ranking"] = Ranking(box, s.total);
  return out;
}

py::dict MorrisDict(const Box& box, const gsa::MorrisDesign& d, const gsa::MorrisIndices& m) {
  py::dict out;
  out["names"] = box.names;
  for (const auto& [name, e] :
       {std::pair{std::string("mu"), &m.mu}, std::pair{std::string("mu_star"), &m.mu_star},
        std::pair{std::string("sigma"), &m.sigma}}) {
    out[py::str(name)] = Field(*e, &gsa::Estimate::value);
    out[py::str(name + "_low")] = Field(*e, &gsa::Estimate::low);
    out[py::str(name + "_high")] = Field(*e, &gsa::Estimate::high);
  }
  py::array_t<double> ee(
      {static_cast<py::ssize_t>(d.trajectories), static_cast<py::ssize_t>(d.inputs)});
  std::copy(m.effects.begin(), m.effects.end(), ee.mutable_data());
  out["effects"] = ee;
  out["evaluations"] = d.trajectories * (d.inputs + 1);
  out["ranking"] = Ranking(box, m.mu_star);
  return out;
}

gsa::SobolDesign SobolOf(const Box& box, py::handle samples, bool second_order, py::handle seed) {
  return {static_cast<int>(box.low.size()),
          Integer(samples, "samples", 2, gsa::kMaxSobolSamples,
                  fmt::format("a power of 2 from 2 to {}", gsa::kMaxSobolSamples)),
          second_order, Seed(seed)};
}

gsa::MorrisDesign MorrisOf(const Box& box, py::handle trajectories, py::handle levels,
                           py::handle seed) {
  return {static_cast<int>(box.low.size()),
          static_cast<int>(Integer(trajectories, "trajectories", 2, 1000000, "2 to 1000000")),
          static_cast<int>(Integer(levels, "levels", 2, 1000, "an even number from 2 to 1000")),
          Seed(seed)};
}

}  // namespace

void BindGsa(py::module_& m) {
  m.def(
      "sobol",
      [](py::object func, py::object bounds, py::object samples, py::object seed, bool second_order,
         py::object bootstrap, py::object names, bool vectorized) {
        const Box box = ReadBounds(bounds, names, "tcpfinger.sobol");
        const gsa::SobolDesign d = SobolOf(box, samples, second_order, seed);
        const int b = Bootstrap(bootstrap);
        const gsa::Design x =
            gsa::ScaleToBounds(gsa::SaltelliSample(d), box.low, box.high, "tcpfinger.sobol");
        const std::vector<double> y = EvaluateAll(func, x, vectorized, "tcpfinger.sobol");
        return SobolDict(box, d, gsa::SobolAnalyze(d, y, b, gsa::BootstrapSeed(d.seed)));
      },
      py::arg("func"), py::arg("bounds"), py::arg("samples"), py::kw_only(), py::arg("seed") = 0,
      py::arg("second_order") = false, py::arg("bootstrap") = 1000, py::arg("names") = py::none(),
      py::arg("vectorized") = false,
      R"doc(Variance-based (Sobol) indices of func over the box `bounds` (docs/sensitivity.md).

Saltelli's sampling on a scrambled Sobol sequence: samples N (a power of 2) base rows,
N (D + 2) calls of func (N (2 D + 2) with second_order). func(x) gets a 1-D array of the D
inputs and returns a number; with vectorized=True func(X) gets all rows at once (an
(n, D) array) and returns n numbers. bounds: [(low, high), ...] or {name: (low, high)}.
Returns a dict: names, S1, ST (first-order and total indices, Saltelli 2010 and Jansen
estimators) with S1_low/S1_high, ST_low/ST_high (95 % bootstrap intervals), S2 and its
intervals (D x D, i < j, NaN elsewhere) with second_order, mean, variance, evaluations, and
ranking (the names by decreasing ST). The same seed gives the same numbers.)doc");
  m.def(
      "sobol_sample",
      [](py::object bounds, py::object samples, py::object seed, bool second_order) {
        const Box box = ReadBounds(bounds, py::none(), "sobol_sample");
        const gsa::SobolDesign d = SobolOf(box, samples, second_order, seed);
        return Points(gsa::ScaleToBounds(gsa::SaltelliSample(d, "sobol_sample"), box.low, box.high,
                                         "sobol_sample"));
      },
      py::arg("bounds"), py::arg("samples"), py::kw_only(), py::arg("seed") = 0,
      py::arg("second_order") = false,
      "The points sobol() evaluates, as an (N (D + 2), D) array (rows A, A_B^1..A_B^D, B, then "
      "B_A^1..B_A^D with second_order), for evaluating them elsewhere; sobol_analyze() takes the "
      "values back.");
  m.def(
      "sobol_analyze",
      [](py::object bounds, py::object samples, py::object values, py::object seed,
         bool second_order, py::object bootstrap, py::object names) {
        const Box box = ReadBounds(bounds, names, "sobol_analyze");
        const gsa::SobolDesign d = SobolOf(box, samples, second_order, seed);
        const int b = Bootstrap(bootstrap);
        const std::vector<double> y = Doubles(values, "values", "sobol_analyze",
                                              static_cast<std::size_t>(gsa::SaltelliRows(d)) + 1);
        return SobolDict(box, d,
                         gsa::SobolAnalyze(d, y, b, gsa::BootstrapSeed(d.seed), "sobol_analyze"));
      },
      py::arg("bounds"), py::arg("samples"), py::arg("values"), py::kw_only(), py::arg("seed") = 0,
      py::arg("second_order") = false, py::arg("bootstrap") = 1000, py::arg("names") = py::none(),
      "sobol()'s indices from the values of func at sobol_sample()'s rows (the same bounds, "
      "samples, seed and second_order).");
  m.def(
      "morris",
      [](py::object func, py::object bounds, py::object trajectories, py::object levels,
         py::object seed, py::object bootstrap, py::object names, bool vectorized) {
        const Box box = ReadBounds(bounds, names, "tcpfinger.morris");
        const gsa::MorrisDesign d = MorrisOf(box, trajectories, levels, seed);
        const int b = Bootstrap(bootstrap);
        const gsa::Design u = gsa::MorrisSample(d);
        const std::vector<double> y =
            EvaluateAll(func, gsa::ScaleToBounds(u, box.low, box.high, "tcpfinger.morris"),
                        vectorized, "tcpfinger.morris");
        return MorrisDict(box, d, gsa::MorrisAnalyze(d, u, y, b, gsa::BootstrapSeed(d.seed)));
      },
      py::arg("func"), py::arg("bounds"), py::arg("trajectories"), py::kw_only(),
      py::arg("levels") = 4, py::arg("seed") = 0, py::arg("bootstrap") = 1000,
      py::arg("names") = py::none(), py::arg("vectorized") = false,
      R"doc(Morris's elementary effects of func over the box `bounds` (docs/sensitivity.md).

`trajectories` r of D + 1 points on a grid of `levels` p (even) levels: r (D + 1) calls of
func (as in sobol(): func(x) per point, or vectorized=True). An effect is per unit of the
input's range (the input scaled to [0, 1]). Returns a dict: names, mu, mu_star (mean |EE|),
sigma, each with _low/_high (95 % bootstrap intervals over the trajectories), effects
(r x D), evaluations, and ranking (the names by decreasing mu_star).)doc");
  m.def(
      "morris_sample",
      [](py::object bounds, py::object trajectories, py::object levels, py::object seed) {
        const Box box = ReadBounds(bounds, py::none(), "morris_sample");
        const gsa::MorrisDesign d = MorrisOf(box, trajectories, levels, seed);
        return Points(gsa::ScaleToBounds(gsa::MorrisSample(d, "morris_sample"), box.low, box.high,
                                         "morris_sample"));
      },
      py::arg("bounds"), py::arg("trajectories"), py::kw_only(), py::arg("levels") = 4,
      py::arg("seed") = 0,
      "The points morris() evaluates, as an (r (D + 1), D) array, trajectory by trajectory.");
  m.def(
      "morris_analyze",
      [](py::object bounds, py::object trajectories, py::object values, py::object levels,
         py::object seed, py::object bootstrap, py::object names) {
        const Box box = ReadBounds(bounds, names, "morris_analyze");
        const gsa::MorrisDesign d = MorrisOf(box, trajectories, levels, seed);
        const int b = Bootstrap(bootstrap);
        const gsa::Design u = gsa::MorrisSample(d, "morris_analyze");
        const std::vector<double> y =
            Doubles(values, "values", "morris_analyze", static_cast<std::size_t>(u.rows) + 1);
        return MorrisDict(
            box, d, gsa::MorrisAnalyze(d, u, y, b, gsa::BootstrapSeed(d.seed), "morris_analyze"));
      },
      py::arg("bounds"), py::arg("trajectories"), py::arg("values"), py::kw_only(),
      py::arg("levels") = 4, py::arg("seed") = 0, py::arg("bootstrap") = 1000,
      py::arg("names") = py::none(),
      "morris()'s indices from the values of func at morris_sample()'s rows (the same bounds, "
      "trajectories, levels and seed).");
}

}  // namespace tcpfinger::python
