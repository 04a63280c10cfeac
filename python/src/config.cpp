// tcpfinger.Config, load(), parse(): configs from files, TOML text and nested dicts, changed
// with the checks and messages of the command line's --set, --model and --solver.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>

#include "common.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/params/config_files.hpp"
#include "tcpfinger/params/names.hpp"
#include "tcpfinger/results/table.hpp"

namespace tcpfinger::python {

std::shared_ptr<const FingerSystem> PyConfig::System() {
  if (!system_) system_ = std::make_shared<const FingerSystem>(*config);
  return system_;
}

void PyConfig::Replace(Config c) {
  config = std::make_shared<const Config>(std::move(c));
  system_.reset();
}

InputFiles PyConfig::Inputs() const {
  InputFiles in;
  in.cwd = cwd;
  AddConfigInputs(in.uses, config->source, *config);
  return in;
}

std::string StripPosition(const std::string& message, const std::string& source,
                          const std::string& context) {
  // "<source>:<line>:<col>: rest" -> "<context>: rest"; "<source>: rest" -> "<context>: rest"
  const std::string prefix = source + ":";
  if (message.compare(0, prefix.size(), prefix) != 0) return message;
  std::size_t i = prefix.size();
  for (int field = 0; field < 2; ++field) {
    const std::size_t start = i;
    while (i < message.size() && std::isdigit(static_cast<unsigned char>(message[i]))) ++i;
    if (i == start || i >= message.size() || message[i] != ':') {
      i = prefix.size();
      break;
    }
    ++i;
  }
  std::string rest = message.substr(i);
  if (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
  return context + ": " + rest;
}

namespace {

// --- nested dict -> TOML ------------------------------------------------------------------

bool IsBareKey(const std::string& k) {
  if (k.empty()) return false;
  for (const char c : k)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') return false;
  return true;
}

std::string Key(const std::string& k) { return IsBareKey(k) ? k : TomlQuote(k); }

bool IsMapping(py::handle v) {
  return py::isinstance(v, py::module_::import("collections.abc").attr("Mapping"));
}

// the deepest nesting of lists and dicts a config value may have (a config's deepest is 3: a
// fit experiment's inline table of arrays); deeper is a mistake, not a config
constexpr int kMaxDepth = 32;

// the dicts and lists being converted (their ids): a value that contains itself is refused
// instead of recursing until the stack overflows
class Nesting {
 public:
  Nesting(std::vector<const void*>& open, py::handle v, const std::string& name,
          const std::string& path)
      : open_(open) {
    if (std::find(open.begin(), open.end(), v.ptr()) != open.end())
      throw InputError(fmt::format("{}: {}: the value contains itself", name, path));
    if (static_cast<int>(open.size()) >= kMaxDepth)
      throw InputError(
          fmt::format("{}: {}: lists and dicts nested more than {} deep: expected a config value",
                      name, ShortenValue(path, 80), kMaxDepth));
    open.push_back(v.ptr());
  }
  ~Nesting() { open_.pop_back(); }
  Nesting(const Nesting&) = delete;
  Nesting& operator=(const Nesting&) = delete;

 private:
  std::vector<const void*>& open_;
};

// a dict's items as (key text, value) pairs (a Mapping that is not a dict: through dict())
std::vector<std::pair<std::string, py::object>> Items(py::handle v, const std::string& name,
                                                      const std::string& path) {
  const py::dict d = py::isinstance<py::dict>(v) ? py::reinterpret_borrow<py::dict>(v)
                                                 : py::dict(py::reinterpret_borrow<py::object>(v));
  std::vector<std::pair<std::string, py::object>> out;
  for (const auto& [k, x] : d) {
    if (!py::isinstance<py::str>(k))
      throw py::type_error(
          fmt::format("{}: {}: a config key must be a string, got {}", name, path, TypeName(k)));
    out.emplace_back(k.cast<std::string>(), py::reinterpret_borrow<py::object>(x));
  }
  return out;
}

std::string Value(py::handle v, const std::string& name, const std::string& path,
                  std::vector<const void*>& open);

std::string InlineTable(py::handle v, const std::string& name, const std::string& path,
                        std::vector<const void*>& open) {
  const Nesting nest(open, v, name, path);
  std::string out = "{";
  bool first = true;
  for (const auto& [key, x] : Items(v, name, path)) {
    out += (first ? "" : ", ") + Key(key) + " = " + Value(x, name, path + "." + key, open);
    first = false;
  }
  return out + "}";
}

std::string Value(py::handle v, const std::string& name, const std::string& path,
                  std::vector<const void*>& open) {
  if (v.is_none()) throw InputError(fmt::format("{}: {}: None is not a config value", name, path));
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::str>(v)) return TomlQuote(v.cast<std::string>());
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (!std::isfinite(x))
      throw InputError(
          fmt::format("{}: {}: expected a finite number, got {}", name, path, FormatNumber(x)));
    return FormatNumber(x);
  }
  if (py::hasattr(v, "__fspath__"))
    return TomlQuote(py::module_::import("os").attr("fspath")(v).cast<std::string>());
  // NumPy arrays and scalars: their Python equivalents (an array's size first: a view of 6e7
  // elements would be gigabytes of Python numbers)
  if (py::hasattr(v, "tolist") && py::hasattr(v, "dtype")) {
    const Nesting nest(open, v, name, path);
    if (py::isinstance<py::array>(v) &&
        static_cast<std::size_t>(py::reinterpret_borrow<py::array>(v).size()) > kMaxOutputSamples)
      throw InputError(fmt::format("{}: {}: an array of {} values, expected at most {:.3g}", name,
                                   path, py::reinterpret_borrow<py::array>(v).size(),
                                   static_cast<double>(kMaxOutputSamples)));
    return Value(v.attr("tolist")(), name, path, open);
  }
  if (IsMapping(v)) return InlineTable(v, name, path, open);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    const Nesting nest(open, v, name, path);
    std::string out = "[";
    std::size_t i = 0;
    for (const auto& x : v) {
      out += (i ? ", " : "") + Value(x, name, fmt::format("{}[{}]", path, i), open);
      ++i;
      if (out.size() > kMaxInputFileBytes)  // as a config file: at most 2 GiB of TOML
        throw InputError(fmt::format("{}: {}: more than the 2 GiB limit of a config file", name,
                                     ShortenValue(path, 80)));
    }
    return out + "]";
  }
  throw InputError(
      fmt::format("{}: {}: a {} is not a config value (expected a number, string, bool, list or "
                  "dict)",
                  name, path, TypeName(v)));
}

}  // namespace

std::string TomlDocument(py::handle mapping, const std::string& name) {
  if (!IsMapping(mapping))
    throw InputError(fmt::format(
        "{}: expected a dict of tables, e.g. {{\"input\": {{...}}, \"simulation\": {{...}}}}",
        name));
  std::vector<const void*> open;
  const Nesting root(open, mapping, name, "the config");
  std::string top, tables;
  for (const auto& [key, v] : Items(mapping, name, "the config")) {
    if (IsMapping(v)) {
      const Nesting table(open, v, name, key);
      tables += fmt::format("\n[{}]\n", Key(key));
      for (const auto& [key2, v2] : Items(v, name, key))
        tables += Key(key2) + " = " + Value(v2, name, key + "." + key2, open) + "\n";
    } else {
      top += Key(key) + " = " + Value(v, name, key, open) + "\n";
    }
  }
  return top + tables;
}

Config ParseGenerated(const std::string& text, const std::filesystem::path& source,
                      const std::string& context) {
  return WithoutPosition(source.string(), context, [&] { return ParseConfig(text, source); });
}

PyConfigPtr CopyConfig(const PyConfig& c) { return std::make_shared<PyConfig>(c); }

std::vector<double> Doubles(py::handle a, const std::string& what, const std::string& context,
                            std::size_t max_count, bool finite) {
  if (a.is_none() || py::isinstance<py::str>(a) || py::isinstance<py::bytes>(a) || IsMapping(a))
    throw py::type_error(
        fmt::format("{}: {}: expected an array of numbers, got {}", context, what, TypeName(a)));
  // a NumPy array's size before it is copied (a view of 6e7 elements is no 480 MB copy)
  if (py::isinstance<py::array>(a)) {
    const auto given = py::reinterpret_borrow<py::array>(a);
    if (given.ndim() == 1 && static_cast<std::size_t>(given.size()) > max_count)
      throw InputError(fmt::format("{}: {}: {} values, expected at most {:.3g}", context, what,
                                   given.size(), static_cast<double>(max_count)));
  }
  const auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!arr) throw InputError(fmt::format("{}: {}: expected an array of numbers", context, what));
  if (arr.ndim() != 1)
    throw InputError(
        fmt::format("{}: {}: expected a 1-D array, got {} dimensions", context, what, arr.ndim()));
  const auto n = static_cast<std::size_t>(arr.size());
  if (n > max_count)
    throw InputError(fmt::format("{}: {}: {} values, expected at most {:.3g}", context, what, n,
                                 static_cast<double>(max_count)));
  std::vector<double> v(arr.data(), arr.data() + n);
  if (finite)
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(v[i]))
        throw InputError(fmt::format("{}: {}[{}] = {}: expected a finite number", context, what, i,
                                     FormatNumber(v[i])));
  return v;
}

namespace {

PyConfigPtr FromText(std::string text, const std::filesystem::path& source, bool generated) {
  auto c = std::make_shared<PyConfig>();
  c->Replace(generated ? ParseGenerated(text, source, source.string()) : ParseConfig(text, source));
  c->generated = generated;
  return c;
}

PyConfigPtr Set(const PyConfigPtr& self, py::object path, py::object value) {
  // a value as --set takes it: a finite number (inf and nan are refused, as in a file), or the
  // text of a choice, a flag (True/False) or a string key
  struct One {
    std::string key;
    std::optional<double> number;
    std::string text;
  };
  std::vector<One> sets;
  auto add = [&](const std::string& key, py::handle v) {
    // a str or bool for a numeric key: Number's TypeError (as before text keys were settable)
    const bool text_key = !IsNumericConfigPath(key);
    if (text_key && py::isinstance<py::bool_>(v))
      sets.push_back({key, std::nullopt, v.cast<bool>() ? "true" : "false"});
    else if (text_key && py::isinstance<py::str>(v))
      sets.push_back({key, std::nullopt, v.cast<std::string>()});
    else
      sets.push_back(
          {key, Number(v, fmt::format("{} (after --set): set {}", self->name(), ShortenValue(key))),
           ""});
  };
  if (py::isinstance<py::str>(path)) {
    if (value.is_none()) throw py::type_error("Config.set(path, value): value is missing");
    add(path.cast<std::string>(), value);
  } else if (IsMapping(path)) {
    if (!value.is_none())
      throw py::type_error("Config.set(mapping): no value goes with a mapping of path: value");
    for (const auto& [k, v] : Items(path, self->name(), "Config.set")) add(k, v);
  } else {
    throw py::type_error("Config.set: expected set(path, value) or set({path: value, ...})");
  }
  // as --set: every value written, then the whole config checked once
  Config c = *self->config;
  for (const One& o : sets) {
    if (o.number)
      SetConfigValue(c, o.key, *o.number);
    else
      SetConfigText(c, o.key, o.text);
  }
  ValidateConfig(c, self->name() + " (after --set)");
  std::vector<std::string> unused;
  for (const One& o : sets)
    if (const auto why = UnusedConfigValue(c, o.key))
      unused.push_back(fmt::format("set {} = {} has no effect: {}", o.key,
                                   o.number ? FormatNumber(*o.number) : o.text, *why));
  self->Replace(std::move(c));
  for (const auto& w : unused) Warn(w, "NoEffectWarning");
  return self;
}

PyConfigPtr SetInput(const PyConfigPtr& self, py::handle t, py::handle u, py::object quantity) {
  const std::string context = self->name() + " (after set_input)";
  Config c = *self->config;
  if (!quantity.is_none()) {
    const std::string q = Text(quantity, context + ": quantity");
    const auto value = ValueIn(kQuantityNames, q);
    if (!value) {
      std::string list;
      for (const auto& n : NamesOf(kQuantityNames))
        list += (list.empty() ? "\"" : " | \"") + n + "\"";
      throw InputError(
          fmt::format("{}: input.quantity: expected {}, got \"{}\"", context, list, q));
    }
    c.actuators[0].input.quantity = *value;
  }
  // not-finite values: the [input] table's own check names input.points[i]
  const std::vector<double> tv = Doubles(t, "t", context, kMaxOutputSamples, false),
                            uv = Doubles(u, "u", context, kMaxOutputSamples, false);
  if (tv.size() != uv.size())
    throw InputError(
        fmt::format("{}: input.points: t has {} values and u has {}: expected one u per t", context,
                    tv.size(), uv.size()));
  Profile p;
  p.kind = ProfileKind::kTable;
  for (std::size_t i = 0; i < tv.size(); ++i) p.points.emplace_back(tv[i], uv[i]);
  c.actuators[0].input.profile = std::move(p);
  // read back as a file with this [input] table: the checks (and the default muscle of an
  // electric input) are the config file's
  if (c.actuators[0].input.quantity == Quantity::kForce)
    c.actuators[0].muscle.model = MuscleKind::kNone;
  Config checked = ParseGenerated(ToToml(c), c.source, context);
  // the analysis tables are no part of the model's record: as they were, where the file gave
  // them
  checked.fit = c.fit;
  checked.sweep = c.sweep;
  checked.sensitivity = c.sensitivity;
  checked.tune = c.tune;
  checked.key_positions = c.key_positions;
  self->Replace(std::move(checked));
  return self;
}

py::tuple ConfigState(const PyConfig& c) {
  // the record with the analysis tables as resolved: it reads back to the same snapshot
  std::string text = ToToml(*c.config);
  for (const char* t : {"fit", "sweep", "sensitivity", "tune"})
    if (const std::string table = AnalysisTableToml(*c.config, t); !table.empty())
      text += "\n" + table;
  return py::make_tuple(text, c.name(), c.generated);
}

PyConfigPtr ConfigFromState(py::handle state) {
  if (!py::isinstance<py::tuple>(state) || py::len(state) != 3)
    throw py::type_error("Config state: expected the 3-tuple of Config.__getstate__()");
  const auto s = py::reinterpret_borrow<py::tuple>(state);
  auto c = std::make_shared<PyConfig>();
  const std::string name = Text(s[1], "Config state: name");
  c->Replace(ParseGenerated(Text(s[0], "Config state: TOML"), name, name));
  c->generated = s[2].cast<bool>();
  return c;
}

template <class E, std::size_t N>
void SetChoice(const PyConfigPtr& self, const NamedValue<E> (&names)[N], const std::string& what,
               const std::string& name, void (*assign)(Config&, E)) {
  const auto v = ValueIn(names, name);
  if (!v) {
    std::string list;
    for (const auto& n : NamesOf(names)) list += (list.empty() ? "\"" : " | \"") + n + "\"";
    throw InputError(fmt::format("{}: expected {}, got \"{}\"", what, list, name));
  }
  Config c = *self->config;
  assign(c, *v);
  ValidateConfig(c, self->name() + " (after --model/--solver)");
  self->Replace(std::move(c));
}

}  // namespace

void BindConfig(py::module_& m) {
  py::class_<PyConfig, PyConfigPtr> cls(m, "Config", R"doc(
A validated tcpfinger run config (docs/config.md): the finger, tendon, muscle, input, initial
state and simulation options.

Make one with tcpfinger.load("finger.toml"), tcpfinger.parse(text), or Config(dict) from a
nested dict of tables, e.g.

    cfg = tcpfinger.Config({
        "input": {"quantity": "power", "type": "step", "value": 1.0, "t1": 2.0},
        "simulation": {"duration": 4.0, "output_dt": 0.01},
    })

Every value is checked as in a config file; a bad one raises tcpfinger.InputError with the
command line's message. Change numeric values with set() (as --set), the input profile with
set_input(), the equations with .model and the integrator with .solver.
)doc");
  cls.def(py::init([](py::handle table, const std::string& name) {
            return FromText(TomlDocument(table, name), name, true);
          }),
          py::arg("table"), py::arg("name") = "<dict>",
          "A config from a nested dict of tables ({\"finger\": {...}, \"input\": {...}, ...}) with "
          "the keys of "
          "docs/config.md; lists and NumPy arrays for arrays. Relative file paths are relative to "
          "the current "
          "folder. `name` names the config in messages.");
  cls.def_property_readonly(
      "source", [](const PyConfig& c) { return c.name(); },
      "The file it was loaded from (as given), or the name of a dict or text.");
  cls.def("set", &Set, py::arg("path"), py::arg("value") = py::none(), R"doc(
Sets values by config path, as the command line's --set: set("finger.stiffness[0]", 0.02)
(0-based index; an array path without an index sets every element), or several at once with
set({"finger.lengths[0]": 0.04, "finger.com[0]": 0.02}) (checked together, as several --set).
A choice, flag or name takes a str or bool: set("simulation.solver", "bdf"),
set("simulation.isometric", True) (a choice's names as in docs/config.md).
Raises InputError with --set's message for an unknown path or a value the checks refuse (the
config is then unchanged); warns NoEffectWarning for a value that cannot change a run. Returns
the config itself.
)doc");
  cls.def(
      "get",
      [](const PyConfig& c, const std::string& path) { return GetConfigValue(*c.config, path); },
      py::arg("path"),
      "The numeric value at a config path (an array path without an index: element 0).");
  cls.def(
      "unused",
      [](const PyConfig& c, const std::string& path) { return UnusedConfigValue(*c.config, path); },
      py::arg("path"),
      "Why the value at `path` cannot change a run of this config, or None if it can.");
  cls.def("set_input", &SetInput, py::kw_only(), py::arg("t"), py::arg("u"),
          py::arg("quantity") = py::none(),
          R"doc(
Replaces the input by a `table` profile through the points (t[i], u[i]): piecewise linear, held
beyond the ends (docs/config.md). `t` in s, strictly increasing; `u` in the quantity's unit
("force" N, "power" W, "voltage" V, "current" A, "temperature" deg C); `quantity` defaults to the
config's. Checked as an [input] table in a file (InputError with its message otherwise). An
electric input on a config without a muscle gets the default thermal muscle, a force input
drops the muscle, as in a file. Returns the config itself.
)doc");
  cls.def_property(
      "model", [](const PyConfig& c) { return std::string(ModelKindName(c.config->finger.model)); },
      [](const PyConfigPtr& self, const std::string& v) {
        SetChoice<ModelKind>(self, kModelKindNames, "--model", v,
                             [](Config& c, ModelKind k) { c.finger.model = k; });
      },
      "The equations of motion, \"full\" or \"paper\" (finger.model; the command line's --model).");
  cls.def_property(
      "solver",
      [](const PyConfig& c) { return std::string(SolverName(c.config->simulation.solver)); },
      [](const PyConfigPtr& self, const std::string& v) {
        SetChoice<Solver>(self, kSolverNames, "--solver", v,
                          [](Config& c, Solver s) { c.simulation.solver = s; });
      },
      "The integrator, \"rk45\", \"rk4\", \"bdf\" or \"rosenbrock\" (simulation.solver; the "
      "command line's --solver).");
  cls.def_property_readonly(
      "quantity",
      [](const PyConfig& c) {
        return std::string(QuantityName(c.config->actuators[0].input.quantity));
      },
      "What the input prescribes: \"force\", \"power\", \"voltage\", \"current\" or "
      "\"temperature\".");
  cls.def(
      "copy", [](const PyConfig& c) { return CopyConfig(c); }, "An independent copy.");
  cls.def("__copy__", [](const PyConfig& c) { return CopyConfig(c); });
  cls.def(
      "__deepcopy__", [](const PyConfig& c, py::handle) { return CopyConfig(c); }, py::arg("memo"));
  cls.def(
      "to_toml", [](const PyConfig& c) { return ToToml(*c.config); },
      "The complete resolved config as TOML (every value, file paths absolute), as a run record "
      "holds it.");
  cls.def(
      "to_dict", [](const PyConfig& c) { return ParseTomlText(ToToml(*c.config)); },
      "The complete resolved config as a nested dict (Config(d) makes it again).");
  cls.def(
      "run_record",
      [](const PyConfig& c, const std::string& command) { return RunRecord(*c.config, command); },
      py::arg("command") = "",
      "The run record text: the resolved config with the program version.");
  // by handle: the message of a wrong call shows repr() of its arguments, also of a Config made
  // by Config.__new__ without __init__ (by reference, that repr would fail the same way, again)
  cls.def("__repr__", [](py::handle self) -> std::string {
    const auto* p = self.cast<const PyConfig*>();
    if (!p || !p->config) return "<tcpfinger.Config (not initialised)>";
    const PyConfig& c = *p;
    return fmt::format("<tcpfinger.Config {} ({} input, {} model, {})>", c.name(),
                       QuantityName(c.config->actuators[0].input.quantity),
                       ModelKindName(c.config->finger.model),
                       SolverName(c.config->simulation.solver));
  });
  // pickle: (tcpfinger._config_from_state, (state,)), not cls.__new__ + __setstate__ (a bare
  // Config.__new__ is refused: no object without its C++ value); the function is the package's
  // (__init__.py): pickle stores a function by name, which an extension's function has not
  cls.def("__getstate__", &ConfigState);
  cls.def("__reduce__", [](py::handle self) {
    return py::make_tuple(py::module_::import("tcpfinger").attr("_config_from_state"),
                          py::make_tuple(ConfigState(self.cast<const PyConfig&>())));
  });
  m.def("_config_from_state", &ConfigFromState, py::arg("state"),
        "A Config from Config.__getstate__() (for pickle).");
  NoBareNew(cls, "Config(dict), load(path) or parse(text)");

  m.def(
      "load",
      [](const std::filesystem::path& path) { return FromText(ReadConfigText(path), path, false); },
      py::arg("path"),
      "Reads and checks a config file (TOML, docs/config.md), as `tcpfinger simulate` does.");
  m.def(
      "parse",
      [](const std::string& text, const std::string& source) {
        return FromText(text, source, false);
      },
      py::arg("text"), py::arg("source") = "<string>",
      "Parses config TOML text; `source` names it in messages and anchors relative paths.");
  m.def("config_paths", &ConfigValuePaths, "Every numeric config path that Config.set accepts.");
}

}  // namespace tcpfinger::python
