// The [controller] table (params/controller.hpp): one declaration per key.
#include <fmt/format.h>

#include <cmath>

#include "schema_declare.hpp"

namespace tcpfinger::schema {

// --- [controller] ---------------------------------------------------------------------------

Group<ControllerParams> ControllerGroup() {
  using C = ControllerParams;
  Group<C> g;
  g.table = "controller";
  g.summary = "optional (replaces [input])";
  g.owner = [](Config& c) -> C& { return c.controller; };
  g.context = [](const Config& c) { return Context{&c, nullptr}; };
  g.present = [](const Config& c) { return c.controller.enabled(); };
  g.absent_why = "without a [controller] table";
  auto out_unit = [](const C& c) { return std::string(QuantityUnit(c.quantity)); };
  auto gain_unit = [](const char* per) {
    return [per](const C& c) {
      return fmt::format("{}/({}{})", QuantityUnit(c.quantity), MeasureUnit(c.measure), per);
    };
  };
  g.keys = {
      Choice("type", &C::type, kControllerKindNames)
          .Required()
          .ChoiceDocs({"a discrete PID law with zero-order hold (docs/control.md)"})
          .Means("the feedback law"),
      Choice("quantity", &C::quantity, kControlQuantityNames)
          .ChoiceDocs({"the tendon force F in N", "electrical power in W",
                       "voltage across the muscle in V", "current through the muscle in A"})
          .Means("what the controller's output u drives, as `input.quantity` does"),
      Choice("measure", &C::measure, kMeasureNames)
          .Required()
          .ChoiceDocs({"q1, rad", "q2, rad", "q3, rad", "q1 + q2 + q3, rad", "fingertip x, m",
                       "fingertip y, m", "tendon excursion s, m", "tendon force F, N"})
          .Means("the controlled signal y"),
      Member("kp", KeyType::kNumber, &C::kp)
          .UnitOf(gain_unit(""), "output unit / measured unit")
          .Means("proportional gain"),
      Member("ki", KeyType::kNumber, &C::ki)
          .UnitOf(gain_unit(" s"), "output unit / (measured unit s)")
          .Means("integral gain"),
      Member("kd", KeyType::kNumber, &C::kd)
          .UnitOf(gain_unit("/s"), "output unit s / measured unit")
          .Means("derivative gain"),
      Member("feedforward_gain", KeyType::kNumber, &C::feedforward_gain)
          .UnitOf(gain_unit(""), "output unit / measured unit")
          .OmitDefault()
          .Means("static feedforward: ff(t) = feedforward_gain r(t) (plus the "
                 "[controller.feedforward] profile) is added to the law's output"),
      Member("sample_time", KeyType::kNumber, &C::sample_time)
          .Unit("s")
          .In(Positive("a positive sample time in s"))
          .Check([](const C& c, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (ctx.config && ctx.config->simulation.duration / c.sample_time > 1e7)
              return Violation{path,
                               fmt::format("expected at most 1e7 samples in the run, got {:.3g}",
                                           ctx.config->simulation.duration / c.sample_time)};
            return std::nullopt;
          })
          .Means("Ts: the law runs at t_k = k Ts and its output is held until the next sample"),
      Member("derivative_filter", KeyType::kNumber, &C::derivative_filter)
          .Unit("s")
          .In(NonNegative("a filter time constant >= 0 in s"))
          .Means("Tf of the derivative's first-order filter (0: the plain difference quotient)"),
      Member("output_min", KeyType::kNumber, &C::output_min)
          .UnitOf(out_unit, "controller.quantity's unit")
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if ((c.quantity == Quantity::kForce || c.quantity == Quantity::kPower) &&
                    c.output_min < 0)
                  return Violation{path, fmt::format("expected a {} >= 0 {} (a tendon pulls, power "
                                                     "heats), got {}",
                                                     QuantityName(c.quantity),
                                                     QuantityUnit(c.quantity), Num(c.output_min))};
                if (!(c.output_min < c.output_max))
                  return Violation{path, fmt::format("expected less than output_max = {}, got {}",
                                                     Num(c.output_max), Num(c.output_min))};
                return std::nullopt;
              })
          .Means("the output's lower bound (default 0: a heater cannot cool)"),
      Member("output_max", KeyType::kNumber, &C::output_max)
          .UnitOf(out_unit, "controller.quantity's unit")
          .Required()
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!std::isfinite(c.output_max))
                  return Violation{path, "expected a finite upper bound"};
                return std::nullopt;
              })
          .Means("the output's upper bound (the supply's limit)"),
      Choice("anti_windup", &C::anti_windup, kAntiWindupNames)
          .ChoiceDocs({"hold the integral while the output saturates in the error's direction",
                       "always integrate"})
          .Means("integrator anti-windup"),
      Member("max_temperature", KeyType::kNumber, &C::max_temperature)
          .Unit("deg C")
          .OmitNonFinite()
          .Check([](const C& c, const Context& ctx,
                    const std::string& path) -> std::optional<Violation> {
            if (std::isfinite(c.max_temperature) && ctx.config &&
                (ctx.config->actuators.at(0).muscle.model != MuscleKind::kThermal ||
                 c.quantity == Quantity::kForce))
              return Violation{path,
                               "expected a thermal muscle driven by power, voltage or current: "
                               "the supervisor watches its temperature"};
            return std::nullopt;
          })
          .Means("temperature supervisor: above it the output is forced to 0 until the muscle "
                 "is `hysteresis` below it (default: off)"),
      Member("hysteresis", KeyType::kNumber, &C::hysteresis)
          .Unit("K")
          .In(Positive("a positive temperature difference in K"))
          .Means("how far below max_temperature the muscle must cool before the output is "
                 "released"),
      Member("delay", KeyType::kNumber, &C::delay)
          .Unit("s")
          .In(NonNegative("a delay >= 0 in s"))
          .Means("sensor delay: the controller sees y(t - delay) (y(0) before t = delay)"),
      Member("noise", KeyType::kNumber, &C::noise)
          .UnitOf([](const C& c) { return std::string(MeasureUnit(c.measure)); },
                  "controller.measure's unit")
          .In(NonNegative("a standard deviation >= 0"))
          .Means("standard deviation of Gaussian measurement noise (seeded, per sample)"),
      Member("quantization", KeyType::kNumber, &C::quantization)
          .UnitOf([](const C& c) { return std::string(MeasureUnit(c.measure)); },
                  "controller.measure's unit")
          .In(NonNegative("a resolution >= 0"))
          .Means("the sensor's resolution: y is rounded to a multiple of it (0: none)"),
      Member("seed", KeyType::kNumber, &C::seed)
          .Unit("1 (an integer)")
          .Check(
              [](const C& c, const Context&, const std::string& path) -> std::optional<Violation> {
                if (!(c.seed >= 0 && c.seed <= 9007199254740992.0 && std::floor(c.seed) == c.seed))
                  return Violation{
                      path, fmt::format("expected an integer in [0, 2^53], got {}", Num(c.seed))};
                return std::nullopt;
              })
          .Means("the noise's seed: the same seed gives the same noise"),
  };
  g.after_read = [](C& c, detail::TableReader& r, const std::filesystem::path& base) {
    const toml::table* t = r.Table("reference");
    if (!t)
      r.Missing("reference",
                "a [controller.reference] table (type, value, ...) in controller.measure's unit");
    detail::TableReader sub = r.Sub(*t, r.Path("reference"));
    ReadGroup(ReferenceGroup(), c.reference, Context{nullptr, nullptr}, sub, base);
    c.has_feedforward = false;
    if (const toml::table* f = r.Table("feedforward")) {
      c.has_feedforward = true;
      detail::TableReader fsub = r.Sub(*f, r.Path("feedforward"));
      ReadGroup(FeedforwardGroup(), c.feedforward, Context{nullptr, nullptr}, fsub, base);
    }
  };
  g.check = [](const C& c, const Context& ctx) -> std::optional<Violation> {
    if (auto v = ValidateGroup(ReferenceGroup(), c.reference, ctx, "controller.reference."))
      return v;
    if (c.has_feedforward)
      if (auto v = ValidateGroup(FeedforwardGroup(), c.feedforward, ctx, "controller.feedforward."))
        return v;
    // the reference in the measured signal's unit: angles in rad, lengths in m, a force >= 0
    const Profile& p = c.reference.profile;
    double lo = ProfileMin(p), hi = -ProfileMin([&] {
                                 Profile n = p;
                                 n.value = -n.value;
                                 n.before = -n.before;
                                 n.offset = -n.offset;
                                 n.amplitude = -n.amplitude;
                                 for (auto& pt : n.points) pt[1] = -pt[1];
                                 return n;
                               }());
    const std::string key = "controller.reference";
    const char* unit = MeasureUnit(c.measure);
    const double big = std::max(std::abs(lo), std::abs(hi));
    if (std::string_view(unit) == "rad" && big > kTurn)
      return Violation{key, fmt::format("reaches {} rad, more than a full turn: controller.measure "
                                        "= \"{}\" is in rad (degrees?)",
                                        Num(big), MeasureName(c.measure))};
    if (std::string_view(unit) == "m" && big > 1.0)
      return Violation{key, fmt::format("reaches {} m, more than a metre: controller.measure = "
                                        "\"{}\" is in m (mm?)",
                                        Num(big), MeasureName(c.measure))};
    if (c.measure == MeasureKind::kF && lo < 0)
      return Violation{key, fmt::format("goes down to {} N: a tendon force is >= 0", Num(lo))};
    if (c.measure == MeasureKind::kF && c.quantity == Quantity::kForce)
      return Violation{"controller.measure",
                       "expected a signal other than F with controller.quantity = \"force\" (the "
                       "output would be its own measurement)"};
    return std::nullopt;
  };
  return g;
}

}  // namespace tcpfinger::schema
