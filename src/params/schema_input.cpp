// The [input] table and the controller's profiles [controller.reference] and
// [controller.feedforward] (params/input.hpp): one declaration per key.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

// --- [input] --------------------------------------------------------------------------------

namespace {

// the profile types that read a key
std::function<std::optional<NotApplicable>(const InputSpec&, const Context&)> OnlyFor(
    std::vector<ProfileKind> kinds, const std::string& table = "input") {
  return [kinds, table](const InputSpec& in, const Context&) -> std::optional<NotApplicable> {
    if (std::find(kinds.begin(), kinds.end(), in.profile.kind) != kinds.end()) return std::nullopt;
    const char* type = NameIn(kProfileKindNames, in.profile.kind);
    return NotApplicable{fmt::format("to {} type \"{}\"", table, type),
                         fmt::format("{}.type = \"{}\" does not read it", table, type)};
  };
}

std::string TypesText(std::initializer_list<ProfileKind> kinds) {
  std::string s = "type = ";
  for (auto it = kinds.begin(); it != kinds.end(); ++it)
    s += (it == kinds.begin() ? "" : ", ") + std::string(NameIn(kProfileKindNames, *it));
  return s;
}

}  // namespace

double ProfileMin(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant:
      return p.value;
    case ProfileKind::kStep:
      return std::min(p.value, p.before);
    case ProfileKind::kTable:
    case ProfileKind::kCsv: {
      double m = p.points.front()[1];
      for (const auto& pt : p.points) m = std::min(m, pt[1]);
      return m;
    }
    case ProfileKind::kSine:
    case ProfileKind::kChirp:
      return std::min(p.before, p.offset - std::abs(p.amplitude));
    case ProfileKind::kPwm:
      return std::min(p.amplitude, p.before);
  }
  return 0.0;
}

namespace {

// the key that holds the profile's minimum (for an error message that points at it)
std::string ProfileMinKey(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::kConstant:
      return "input.value";
    case ProfileKind::kStep:
      return p.before < p.value ? "input.before" : "input.value";
    case ProfileKind::kTable:
      return "input.points";
    case ProfileKind::kCsv:
      return "input.file";
    case ProfileKind::kSine:
    case ProfileKind::kChirp:
      return p.before < p.offset - std::abs(p.amplitude) ? "input.before" : "input.offset";
    case ProfileKind::kPwm:
      return p.before < p.amplitude ? "input.before" : "input.amplitude";
  }
  return "input.type";
}

// a profile's values by what they are: a force of a few newtons, a power of a few watts, ...
std::optional<Plausibility> InputPlausible(const InputSpec& in) {
  switch (in.quantity) {
    case Quantity::kForce:
      return Plausibility{0.0, 100.0, {}, {}};
    case Quantity::kPower:
      return Plausibility{0.0, 20.0, UnitMistake{1e-3, 0.0, "mW"}, {}};
    case Quantity::kVoltage:
      return Plausibility{0.0, 200.0, UnitMistake{1e-3, 0.0, "mV"}, {}};
    case Quantity::kCurrent:
      return Plausibility{0.0, 10.0, UnitMistake{1e-3, 0.0, "mA"}, {}};
    case Quantity::kTemperature:
      return Plausibility{-50.0, 350.0, kKelvin, {}};
  }
  return std::nullopt;
}

// [input], or the profile of [controller.reference] (in the measured signal's unit) or of
// [controller.feedforward] (in the controller output's unit): the same profile keys (type,
// value, points, ...), the two controller profiles without quantity and fan
enum class ProfileRole { kInput, kReference, kFeedforward };

Group<InputSpec> MakeProfileGroup(const std::string& table, ProfileRole role) {
  using In = InputSpec;
  using P = Profile;
  using PK = ProfileKind;
  Group<In> g;
  g.table = table;
  if (role == ProfileRole::kReference) {
    g.summary = "required with [controller]";
    g.owner = [](Config& c) -> In& { return c.controller.reference; };
    g.context = [](const Config& c) { return Context{&c, nullptr}; };
    g.present = [](const Config& c) { return c.controller.enabled(); };
    g.absent_why = "without a [controller]";
  } else if (role == ProfileRole::kFeedforward) {
    g.summary = "optional with [controller]";
    g.owner = [](Config& c) -> In& { return c.controller.feedforward; };
    g.context = [](const Config& c) { return Context{&c, nullptr}; };
    g.present = [](const Config& c) {
      return c.controller.enabled() && c.controller.has_feedforward;
    };
    g.absent_why = "without a [controller.feedforward] table";
  } else {
    g.summary = "required (unless a [controller] computes the input)";
    g.required = true;
    g.required_what = "an [input] table (quantity, type, ...)";
    g.owner = [](Config& c) -> In& { return c.actuators.front().input; };
    g.context = [](const Config& c) {
      return Context{&c, &c.actuators.front().input, &c.actuators.front().muscle};
    };
    g.present = [](const Config& c) { return !c.controller.enabled() && !c.actuator_form(); };
    g.absent_why = "with a [controller] (it computes the input)";
  }
  std::function<std::string(const In&)> qty_unit = [](const In& in) {
    return std::string(QuantityUnit(in.quantity));
  };
  std::string qty_doc = "quantity's unit";
  if (role == ProfileRole::kReference) {
    qty_unit = [](const In&) { return std::string("controller.measure's unit"); };
    qty_doc = "controller.measure's unit (rad, m or N)";
  } else if (role == ProfileRole::kFeedforward) {
    qty_unit = [](const In&) { return std::string("controller.quantity's unit"); };
    qty_doc = "controller.quantity's unit (N, W, V or A)";
  }
  auto only = [table](std::vector<ProfileKind> kinds) { return OnlyFor(std::move(kinds), table); };
  const auto timed = {PK::kStep, PK::kSine, PK::kPwm, PK::kChirp};
  const auto sines = {PK::kSine, PK::kChirp};
  g.keys = {
      Choice("quantity", &In::quantity, kQuantityNames)
          .ChoiceDocs({"the tendon force F in N (force input simulation, FIS)",
                       "electrical power in W", "voltage across the muscle in V",
                       "current through the muscle in A",
                       "the muscle temperature in deg C (drives the thermal force law directly)"})
          .Means("what the profile prescribes; electric inputs and temperature need a muscle "
                 "(default: "
                 "`thermal`)"),
      Choice("type", &In::profile, &P::kind, kProfileKindNames)
          .Required()
          .ChoiceDocs(
              {"u = value", "u = value for t0 <= t < t1, else `before` (a pulse with t1)",
               "piecewise linear through `points`, held constant beyond the ends",
               "a measured profile from a CSV file, interpolated like `table`",
               "u = offset + amplitude sin(2 pi frequency (t - t0) + phase) for t0 <= t < t1, "
               "else `before`",
               "a pulse train: amplitude for the first duty x period of each period from t0, "
               "else `before`",
               "a linear frequency sweep: u = offset + amplitude sin(phase + 2 pi (f0 tau + (f1 - "
               "f0) "
               "tau^2 / (2 (t1 - t0)))), tau = t - t0, for t0 <= t < t1 (t1 required), else "
               "`before`; "
               "f0 = `frequency`, f1 = `frequency_end`"})
          .Means("the profile's shape"),
      Member("value", KeyType::kNumber, &In::profile, &P::value)
          .UnitOf(qty_unit, qty_doc)
          .Required()
          .RefusedWhen(only({PK::kConstant, PK::kStep}))
          .Applies(TypesText({PK::kConstant, PK::kStep}))
          .Means("the value u")
          .PlausibleOf(InputPlausible),
      Member("points", KeyType::kPoints, &In::profile, &P::points)
          .UnitOf(qty_unit, "s, " + qty_doc)
          .Required("an array of [t (s), value ({unit})] pairs")
          .RefusedWhen(only({PK::kTable}))
          .Applies(TypesText({PK::kTable}))
          .Means("`[[t, u], ...]`, t strictly increasing; at most 1e7 points")
          .PlausibleOf(InputPlausible),
      Member("file", KeyType::kFile, &In::profile, &P::file)
          .Unit("path")
          .Required("a CSV file path (relative to the config)")
          .ResolvedIn([](In& in) -> std::string& { return in.profile.file_resolved; })
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV file, relative to the config (the run record holds it absolute)"),
      Member("time_column", KeyType::kString, &In::profile, &P::time_column)
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV column of the time, s"),
      Member("value_column", KeyType::kString, &In::profile, &P::value_column)
          .Required("the name of the CSV column with the input")
          .RefusedWhen(only({PK::kCsv}))
          .Applies(TypesText({PK::kCsv}))
          .Means("the CSV column of the input value (in the quantity's unit)"),
      Member("amplitude", KeyType::kNumber, &In::profile, &P::amplitude)
          .UnitOf(qty_unit, qty_doc)
          .Required()
          .RefusedWhen(only({PK::kSine, PK::kPwm, PK::kChirp}))
          .Applies(TypesText({PK::kSine, PK::kPwm, PK::kChirp}))
          .Means("sine or chirp amplitude, or the pwm on-value")
          .PlausibleOf(InputPlausible),
      Member("frequency", KeyType::kNumber, &In::profile, &P::frequency)
          .Unit("Hz")
          .Required()
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .In(Positive("a positive frequency in Hz"))
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            const Profile& p = in.profile;
            if (!ctx.config) return std::nullopt;
            // the periods while the sine is on within the run: from max(t0, 0) to min(t1, duration)
            const double span = std::max(
                0.0, std::min(ctx.config->simulation.duration, p.t1) - std::max(p.t0, 0.0));
            const double f = p.kind == ProfileKind::kChirp ? std::max(p.frequency, p.frequency_end)
                                                           : p.frequency;
            if (f * span > 1e6)
              return Violation{
                  path,
                  fmt::format("expected at most 1e6 periods in the run, got {:.3g}", f * span)};
            return std::nullopt;
          })
          .Means("sine frequency, or the chirp's at t0; at most 1e6 periods in the run")
          .Plausible(0.0, 1000.0),
      Member("frequency_end", KeyType::kNumber, &In::profile, &P::frequency_end)
          .Unit("Hz")
          .Required()
          .RefusedWhen(only({PK::kChirp}))
          .Applies(TypesText({PK::kChirp}))
          .In(Positive("a positive frequency in Hz"))
          .Means("the chirp's frequency at t1")
          .Plausible(0.0, 1000.0),
      Member("phase", KeyType::kNumber, &In::profile, &P::phase)
          .Unit("rad")
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .Means("phase"),
      Member("offset", KeyType::kNumber, &In::profile, &P::offset)
          .UnitOf(qty_unit, qty_doc)
          .RefusedWhen(only(sines))
          .Applies(TypesText(sines))
          .Means("the sine's mean value")
          .PlausibleOf(InputPlausible),
      Member("period", KeyType::kNumber, &In::profile, &P::period)
          .Unit("s")
          .Required()
          .RefusedWhen(only({PK::kPwm}))
          .Applies(TypesText({PK::kPwm}))
          .In(Positive("a positive period in s"))
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            const Profile& p = in.profile;
            if (ctx.config && p.period * 1e6 < ctx.config->simulation.duration && std::isinf(p.t1))
              return Violation{path,
                               fmt::format("expected at most 1e6 periods in the run, got {:.3g}",
                                           ctx.config->simulation.duration / p.period)};
            return std::nullopt;
          })
          .Means("the pwm period; at most 1e6 periods in the run"),
      Member("duty", KeyType::kNumber, &In::profile, &P::duty)
          .Unit("1 (fraction of the period)")
          .RefusedWhen(only({PK::kPwm}))
          .Applies(TypesText({PK::kPwm}))
          .In(Interval(0, 1, true, false, "a duty cycle in (0, 1]"))
          .Means("the fraction of each period that is on"),
      Member("t0", KeyType::kNumber, &In::profile, &P::t0)
          .Unit("s")
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Means("start time"),
      Member("t1", KeyType::kNumber, &In::profile, &P::t1)
          .Unit("s")
          .OmitNonFinite()
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Check([](const In& in, const Context&,
                    const std::string& path) -> std::optional<Violation> {
            if (!(in.profile.t1 > in.profile.t0))
              return Violation{path, fmt::format("expected an end time after t0 = {} s, got {}",
                                                 Num(in.profile.t0), Num(in.profile.t1))};
            if (in.profile.kind == ProfileKind::kChirp && !std::isfinite(in.profile.t1))
              return Violation{
                  path,
                  "expected the chirp's end time in s (the sweep reaches frequency_end at t1)"};
            return std::nullopt;
          })
          .Means("end time (default: never; a chirp needs it)"),
      Member("before", KeyType::kNumber, &In::profile, &P::before)
          .UnitOf(qty_unit, qty_doc)
          .RefusedWhen(only(timed))
          .Applies(TypesText(timed))
          .Means("the value outside [t0, t1)")
          .PlausibleOf(InputPlausible),
      Member("fan", KeyType::kPoints, &In::fan)
          .Unit("s, 1 (0 off, 1 on)")
          .OmitEmpty()
          .Check([](const In& in, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (in.fan.empty()) return std::nullopt;
            for (std::size_t i = 0; i < in.fan.size(); ++i)
              if (in.fan[i][1] != 0.0 && in.fan[i][1] != 1.0)
                return Violation{
                    fmt::format("{}[{}]", path, i),
                    fmt::format("expected the fan off (0) or on (1), got {}", Num(in.fan[i][1]))};
            if (ctx.muscle && (ctx.muscle->model != MuscleKind::kThermal ||
                               in.quantity == Quantity::kTemperature))
              return Violation{path,
                               "expected a thermal muscle with a heat balance (power, voltage or "
                               "current input): "
                               "the fan changes its heat loss"};
            return std::nullopt;
          })
          .Means("the fan, `[[t, 0 or 1], ...]`, t strictly increasing: each value holds from its "
                 "time to "
                 "the next (off before the first); on, the muscle loses heat by forced convection "
                 "(`muscle.heat_loss_fan` or `heat_transfer_coefficient_fan`)"),
  };
  g.after_read = [](In& in, detail::TableReader&, const std::filesystem::path&) {
    Profile& p = in.profile;
    if (p.kind != ProfileKind::kCsv) return;
    const CsvTable csv = CsvTable::Read(p.file_resolved);
    const std::vector<double> t = csv.Times(p.time_column);
    const std::vector<double> u = csv.Numbers(p.value_column);
    if (t.empty()) throw InputError(fmt::format("{}: no data rows", p.file_resolved));
    for (std::size_t i = 0; i < t.size(); ++i) p.points.emplace_back(t[i], u[i]);
  };
  if (role != ProfileRole::kInput) {
    // the controller's profiles have no quantity and no fan; their values are the measured
    // signal's (reference) or the output's (feedforward), any sign
    std::erase_if(g.keys, [](const Key<In>& k) {
      return std::string_view(k.name) == "quantity" || std::string_view(k.name) == "fan";
    });
    for (Key<In>& k : g.keys) k.plausible = nullptr;
    g.check = [table](const In& in, const Context&) -> std::optional<Violation> {
      const Profile& p = in.profile;
      if ((p.kind == ProfileKind::kTable || p.kind == ProfileKind::kCsv) &&
          p.points.size() > 10'000'000)
        return Violation{table + ".points", "expected at most 1e7 points"};
      return std::nullopt;
    };
    return g;
  }
  g.check = [](const In& in, const Context&) -> std::optional<Violation> {
    const Profile& p = in.profile;
    const Quantity qty = in.quantity;
    if ((p.kind == ProfileKind::kTable || p.kind == ProfileKind::kCsv) &&
        p.points.size() > 10'000'000)
      return Violation{"input.points", "expected at most 1e7 points"};
    const double umin = ProfileMin(p);
    if ((qty == Quantity::kForce || qty == Quantity::kPower) && umin < 0)
      return Violation{
          ProfileMinKey(p),
          fmt::format(
              "expected a {} profile >= 0 {} (a tendon pulls, power heats), its minimum is {}",
              QuantityName(qty), QuantityUnit(qty), Num(umin))};
    if (qty == Quantity::kTemperature && umin <= -273.15)
      return Violation{
          ProfileMinKey(p),
          fmt::format("expected temperatures above -273.15 deg C, the minimum is {}", Num(umin))};
    return std::nullopt;
  };
  return g;
}

}  // namespace

const Group<InputSpec>& InputGroup() {
  static const Group<InputSpec> g = MakeProfileGroup("input", ProfileRole::kInput);
  return g;
}

const Group<InputSpec>& ReferenceGroup() {
  static const Group<InputSpec> g =
      MakeProfileGroup("controller.reference", ProfileRole::kReference);
  return g;
}

const Group<InputSpec>& FeedforwardGroup() {
  static const Group<InputSpec> g =
      MakeProfileGroup("controller.feedforward", ProfileRole::kFeedforward);
  return g;
}

}  // namespace tcpfinger::schema
