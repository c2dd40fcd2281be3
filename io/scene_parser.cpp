// Scene files are TOML (toml++). Every key read is recorded so that an unknown key
// (a typo) is an error, not silently ignored; every error names file, line, key,
// value and the accepted range.
#include <toml++/toml.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "io/scene.hpp"
#include "sph/errors.hpp"

namespace thermosph {

namespace {

struct Source {
  std::string file;
  std::set<std::string> overridden;  // full dotted keys set by --set
};

std::string to_text(const toml::node& n) {
  std::ostringstream s;
  if (auto v = n.value<double>(); v && !n.is_string())
    s << *v;
  else if (auto str = n.value<std::string>())
    s << '"' << *str << '"';
  else if (n.is_boolean())
    s << (*n.value<bool>() ? "true" : "false");
  else if (n.is_array())
    s << "[...]";
  else if (n.is_table())
    s << "{...}";
  return s.str();
}

/// True if `s` is well-formed UTF-8 (no overlong forms, no surrogates, <= U+10FFFF).
bool valid_utf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    int len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (len == 0 || i + len > n) return false;
    std::uint32_t cp = len == 1 ? c : len == 2 ? (c & 0x1F) : len == 3 ? (c & 0x0F) : (c & 0x07);
    for (int k = 1; k < len; ++k) {
      if ((p[i + k] >> 6) != 0x2) return false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    static constexpr std::uint32_t min_of[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min_of[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += len;
  }
  return true;
}

/// Reads one TOML table, remembering which keys were consumed.
class Reader {
 public:
  Reader(const toml::table& t, std::string path, const Source& src, int line)
      : table_(t), path_(std::move(path)), src_(src), line_(line) {}

  std::string full(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  int line_of(std::string_view key) const {
    if (const toml::node* n = table_.get(key)) return static_cast<int>(n->source().begin.line);
    return line_;
  }

  [[noreturn]] void fail(std::string_view key, const std::string& value, const std::string& expected) const {
    const std::string k = full(key);
    if (src_.overridden.count(k))
      throw ConfigError(k, value, expected + " (set on the command line with --set)", src_.file, 0);
    throw ConfigError(k, value, expected, src_.file, line_of(key));
  }

  bool has(std::string_view key) const { return table_.get(key) != nullptr; }

  double number(std::string_view key, std::optional<double> fallback, const std::string& unit) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "", "is required: a number (" + unit + ")");
    }
    if (!n->is_number()) fail(key, to_text(*n), "wrong type: expected a number (" + unit + ")");
    const double v = *n->value<double>();
    if (!std::isfinite(v)) fail(key, to_text(*n), "expected a finite number (" + unit + ")");
    return v;
  }
  double positive(std::string_view key, std::optional<double> fallback, const std::string& unit) {
    const double v = number(key, fallback, unit);
    if (!(v > 0.0)) fail(key, num(v), "expected a value > 0 (" + unit + ")");
    return v;
  }
  double non_negative(std::string_view key, std::optional<double> fallback, const std::string& unit) {
    const double v = number(key, fallback, unit);
    if (!(v >= 0.0)) fail(key, num(v), "expected a value >= 0 (" + unit + ")");
    return v;
  }
  double in_range(std::string_view key, std::optional<double> fallback, double lo, double hi, const std::string& unit) {
    const double v = number(key, fallback, unit);
    if (!(v >= lo && v <= hi)) fail(key, num(v), "expected " + num(lo) + " <= value <= " + num(hi) + " (" + unit + ")");
    return v;
  }
  long integer(std::string_view key, std::optional<long> fallback, long lo, long hi) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "", "is required: an integer");
    }
    if (!n->is_integer()) fail(key, to_text(*n), "wrong type: expected an integer");
    const long v = static_cast<long>(*n->value<int64_t>());
    if (v < lo || v > hi)
      fail(key, std::to_string(v), "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool boolean(std::string_view key, bool fallback) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(key, to_text(*n), "wrong type: expected true or false");
    return *n->value<bool>();
  }
  /// A key that takes a number or a keyword: the keyword, or "" for a number (read it
  /// then with number()); anything else is refused.
  std::string string_or_number(std::string_view key) {
    const toml::node* n = table_.get(key);
    if (n && n->is_number()) return "";
    return string(key, std::nullopt);
  }
  std::string string(std::string_view key, std::optional<std::string> fallback) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "", "is required: a string");
    }
    if (!n->is_string()) fail(key, to_text(*n), "wrong type: expected a string");
    std::string v = *n->value<std::string>();
    if (!valid_utf8(v)) fail(key, "", "expected a valid UTF-8 string (it reaches summary.json and the VTK files)");
    return v;
  }
  template <class E>
  E choice(std::string_view key, E fallback, const std::vector<std::pair<std::string, E>>& options) {
    if (!has(key)) {
      used_.insert(std::string(key));
      return fallback;
    }
    const std::string v = string(key, std::nullopt);
    std::string list;
    for (const auto& [name, e] : options) {
      if (name == v) return e;
      list += (list.empty() ? "" : ", ") + name;
    }
    fail(key, '"' + v + '"', "expected one of: " + list);
  }
  std::array<double, 2> pair(std::string_view key, std::optional<std::array<double, 2>> fallback,
                             const std::string& unit) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) {
      if (fallback) return *fallback;
      fail(key, "", "is required: an array of 2 numbers (" + unit + ")");
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number())
      fail(key, to_text(*n), "wrong type: expected an array of 2 numbers (" + unit + ")");
    const std::array<double, 2> v{*(*a)[0].value<double>(), *(*a)[1].value<double>()};
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]))
      fail(key, "[" + num(v[0]) + ", " + num(v[1]) + "]", "expected two finite numbers (" + unit + ")");
    return v;
  }

  /// An array of n = 2 or 3 numbers (the scene's dimension); missing components are 0.
  std::array<double, 3> vec(std::string_view key, std::optional<std::array<double, 3>> fallback,
                            const std::string& unit, int n) {
    used_.insert(std::string(key));
    const toml::node* node = table_.get(key);
    const std::string what = "an array of " + std::to_string(n) + " numbers (" + unit + ")";
    if (!node) {
      if (fallback) return *fallback;
      fail(key, "", "is required: " + what);
    }
    const toml::array* a = node->as_array();
    bool numbers = a && static_cast<int>(a->size()) == n;
    for (int d = 0; numbers && d < n; ++d) numbers = (*a)[d].is_number();
    if (!numbers) {
      const std::string hint =
          a && static_cast<int>(a->size()) == 5 - n
              ? (n == 3 ? "; a 3D scene gives x, y, z (or every body, wall and probe in r, z)" : "; this scene is 2D")
              : "";
      fail(key, to_text(*node), "wrong type: expected " + what + hint);
    }
    std::array<double, 3> v{};
    std::string text = "[";
    bool finite = true;
    for (int d = 0; d < n; ++d) {
      v[d] = *(*a)[d].value<double>();
      finite &= std::isfinite(v[d]);
      text += (d ? ", " : "") + num(v[d]);
    }
    if (!finite) fail(key, text + "]", "expected " + std::to_string(n) + " finite numbers (" + unit + ")");
    return v;
  }
  /// Sub-table (optional): an empty reader if absent.
  Reader table(std::string_view key) {
    used_.insert(std::string(key));
    const toml::node* n = table_.get(key);
    if (!n) return Reader(empty_, full(key), src_, line_);
    if (!n->is_table()) fail(key, to_text(*n), "wrong type: expected a table [" + full(key) + "]");
    return Reader(*n->as_table(), full(key), src_, static_cast<int>(n->source().begin.line));
  }
  /// Array of tables ([[key]]), possibly empty.
  std::vector<Reader> tables(std::string_view key) {
    used_.insert(std::string(key));
    std::vector<Reader> out;
    const toml::node* n = table_.get(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, to_text(*n), "wrong type: expected an array of tables [[" + full(key) + "]]");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = (*a)[i].as_table();
      if (!t) fail(key, to_text((*a)[i]), "wrong type: expected an array of tables [[" + full(key) + "]]");
      out.emplace_back(*t, full(key) + "." + std::to_string(i), src_, static_cast<int>(t->source().begin.line));
    }
    return out;
  }

  /// Every key present must have been read.
  void finish() const {
    for (auto&& [k, v] : table_) {
      if (!used_.count(std::string(k.str()))) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        fail(k.str(), to_text(v), "unknown key (known keys here: " + known + ")");
      }
    }
  }
  int line() const { return line_; }
  const std::string& path() const { return path_; }

  static std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

 private:
  const toml::table& table_;
  std::string path_;
  const Source& src_;
  int line_;
  std::set<std::string> used_;
  static inline const toml::table empty_{};
};

// Apply "a.b.0.c=value" to the document: navigate tables and array indices,
// replace or add the leaf. The value is TOML ("1e-5", "[1, 2]", "true",
// "\"text\"") or, if it does not parse as TOML, a bare string.
void apply_override(toml::table& doc, const std::string& spec, Source& src) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(spec, "", "--set expects key=value, e.g. --set scene.end_time=1e-5", "--set", 0);
  const std::string key = spec.substr(0, eq), value = spec.substr(eq + 1);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  toml::node* cur = &doc;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (auto* t = cur->as_table()) {
      toml::node* next = t->get(parts[i]);
      if (!next) {
        t->insert(parts[i], toml::table{});
        next = t->get(parts[i]);
      }
      cur = next;
    } else if (auto* a = cur->as_array()) {
      char* end = nullptr;
      const long idx = std::strtol(parts[i].c_str(), &end, 10);
      if (*end || idx < 0 || idx >= static_cast<long>(a->size()))
        throw ConfigError(key, value,
                          "no element '" + parts[i] + "' in that array (it has " + std::to_string(a->size()) + ")",
                          "--set", 0);
      cur = a->get(static_cast<std::size_t>(idx));
    } else {
      throw ConfigError(key, value, "'" + parts[i] + "' is not a table", "--set", 0);
    }
  }
  toml::table* parent = cur->as_table();
  if (!parent) throw ConfigError(key, value, "the parent of the last key is not a table", "--set", 0);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};
  }
  parent->insert_or_assign(parts.back(), *parsed.get("v"));
  src.overridden.insert(key);
}

// A key the scene's physics does not use is refused, never silently ignored.
void refuse_unless(Reader& r, bool used, std::initializer_list<const char*> keys, const std::string& why) {
  if (used) return;
  for (const char* k : keys)
    if (r.has(k)) r.fail(k, "", "not used " + why + "; remove the key");
}

void read_strength(Reader& r, Material& m, bool mechanics) {
  m.strength =
      r.choice<StrengthModel>("strength", StrengthModel::Bilinear,
                              {{"bilinear", StrengthModel::Bilinear}, {"johnson_cook", StrengthModel::JohnsonCook}});
  Reader jc = r.table("johnson_cook");
  if (m.strength == StrengthModel::JohnsonCook) {
    refuse_unless(r, false, {"yield_stress", "tangent_modulus", "thermal_softening", "melt_temperature"},
                  "by strength = \"johnson_cook\" (its flow stress is [material.johnson_cook])");
    auto& p = m.johnson_cook;
    p.a = jc.number("A", std::nullopt, "Pa");
    p.b = jc.number("B", std::nullopt, "Pa");
    p.n = jc.number("n", std::nullopt, "dimensionless");
    p.c = jc.number("C", std::nullopt, "dimensionless");
    p.reference_strain_rate = jc.number("reference_strain_rate", 1.0, "1/s");
    p.m = jc.number("m", std::nullopt, "dimensionless");
    p.room_temperature = jc.number("room_temperature", m.reference_temperature, "K");
    p.melt_temperature = jc.number("melt_temperature", std::nullopt, "K");
    jc.finish();
  } else {
    if (r.has("johnson_cook")) r.fail("johnson_cook", "", "needs strength = \"johnson_cook\"");
    const std::optional<double> mech_default = mechanics ? std::nullopt : std::optional<double>(0.0);
    m.yield_stress = r.number("yield_stress", mech_default, "Pa");
    m.tangent_modulus = r.number("tangent_modulus", 0.0, "Pa");
    m.thermal_softening = r.number("thermal_softening", 0.0, "1/K: sigma_y x (1 - this (T - T_ref))");
    m.melt_temperature = r.number("melt_temperature", 0.0, "K, 0 = none");
  }
}

Material read_material(Reader& r, Physics physics, bool conducts, ThermalMaterial& thermal) {
  Material m;
  const bool coupled = physics == Physics::ThermoMechanical;
  const bool mechanics = physics == Physics::Mechanics || coupled;
  const bool heat = physics == Physics::Thermal || coupled;
  // A coupled scene with coupling.conduction = "off" stores heat but never conducts it.
  const bool conduction = physics == Physics::Thermal || (coupled && conducts);
  m.name = r.string("name", std::nullopt);
  m.density = r.number("density", std::nullopt, "kg/m^3");
  if (!(m.density > 0.0)) r.fail("density", Reader::num(m.density), "expected density > 0 (kg/m^3)");
  m.reference_temperature = r.positive("reference_temperature", 293.15, "K");
  refuse_unless(r, mechanics,
                {"youngs_modulus", "poisson_ratio", "yield_stress", "tangent_modulus", "eos", "mie_gruneisen",
                 "strength", "johnson_cook", "thermal_softening", "melt_temperature"},
                "by a thermal scene (no mechanics)");
  refuse_unless(r, coupled, {"taylor_quinney", "expansion_coefficient"},
                "by this scene: plastic heating and thermal expansion need scene.physics = \"thermomechanical\"");
  refuse_unless(r, heat, {"conductivity", "specific_heat", "conductivity_slope", "specific_heat_slope"},
                "by a mechanics scene (isothermal: set scene.physics = \"thermomechanical\" to conduct heat)");
  refuse_unless(r, conduction || !heat, {"conductivity", "conductivity_slope"},
                "with coupling.conduction = \"off\" (adiabatic: heat is stored, never conducted)");
  // Mechanical constants are required only by scenes that run mechanics.
  const std::optional<double> mech_default = mechanics ? std::nullopt : std::optional<double>(0.0);
  m.youngs_modulus = r.number("youngs_modulus", mech_default, "Pa");
  m.poisson_ratio = r.number("poisson_ratio", mech_default, "dimensionless");
  read_strength(r, m, mechanics);
  m.eos = r.choice<EosKind>("eos", EosKind::Linear,
                            {{"linear", EosKind::Linear}, {"mie_gruneisen", EosKind::MieGruneisen}});
  Reader mg = r.table("mie_gruneisen");
  if (m.eos == EosKind::MieGruneisen) {
    m.mg_sound_speed = mg.number("c0", std::nullopt, "m/s");
    m.mg_slope = mg.number("s", std::nullopt, "dimensionless");
    m.mg_gamma = mg.number("gamma0", std::nullopt, "dimensionless");
  }
  mg.finish();
  m.taylor_quinney = r.number("taylor_quinney", 0.9, "dimensionless, fraction of plastic work turned into heat");
  m.expansion_coefficient = r.number("expansion_coefficient", 0.0, "1/K, linear thermal expansion");
  if (m.eos == EosKind::MieGruneisen && r.has("expansion_coefficient"))
    r.fail("expansion_coefficient", "",
           "not used with eos = \"mie_gruneisen\": its Gamma0 rho0 e term already is the thermal pressure (the "
           "heat is in e); remove the key");
  if (mechanics) {
    try {
      m.validate();
    } catch (const ConfigError& e) {
      r.fail(e.key(), e.value(), e.expected());
    }
  }
  const std::optional<double> heat_default = heat ? std::nullopt : std::optional<double>(0.0);
  thermal.conductivity = r.number("conductivity", conduction ? heat_default : std::optional<double>(0.0), "W/m/K");
  thermal.specific_heat = r.number("specific_heat", heat_default, "J/kg/K");
  if (conduction && !(thermal.conductivity > 0.0))
    r.fail("conductivity", Reader::num(thermal.conductivity), "expected k > 0 (W/m/K)");
  if (heat && !(thermal.specific_heat > 0.0))
    r.fail("specific_heat", Reader::num(thermal.specific_heat), "expected c > 0 (J/kg/K)");
  thermal.dependence.conductivity_slope =
      r.in_range("conductivity_slope", 0.0, -0.01, 0.01, "1/K: k = k0 (1 + slope (T - T_ref))");
  thermal.dependence.specific_heat_slope =
      r.in_range("specific_heat_slope", 0.0, -0.01, 0.01, "1/K: c = c0 (1 + slope (T - T_ref))");
  thermal.dependence.reference_temperature = m.reference_temperature;
  // A falling c(T) or k(T) must stay positive up to the melting point, where one is given.
  const double melt = m.melting_point();
  if (melt > 0.0 && !thermal.dependence.valid_at(melt))
    r.fail(thermal.dependence.specific_heat_factor(melt) > 0.01 ? "conductivity_slope" : "specific_heat_slope", "",
           "makes the property vanish below the melting point " + Reader::num(melt) + " K");
  // Isothermal mechanics: the reference temperature matters only to a T-dependent strength.
  if (physics == Physics::Mechanics && !m.temperature_dependent_strength() && r.has("reference_temperature"))
    r.fail("reference_temperature", "",
           "not used by an isothermal mechanics scene whose strength does not depend on temperature; remove the key");
  r.finish();
  return m;
}

void read_coupling(Reader& root, Scene& sc) {
  const bool coupled = sc.physics == Physics::ThermoMechanical;
  if (!coupled && (root.has("coupling") || root.has("phase")))
    root.fail(root.has("coupling") ? "coupling" : "phase", "", "needs scene.physics = \"thermomechanical\"");
  Reader c = root.table("coupling");
  auto& cs = sc.coupling;
  cs.interval = c.non_negative("interval", 0.0, "s, 0 = 0.1 dx^2/alpha (at most a phase/20)");
  cs.conduction = c.choice<ConductionMode>(
      "conduction", ConductionMode::Auto,
      {{"auto", ConductionMode::Auto}, {"on", ConductionMode::On}, {"off", ConductionMode::Off}});
  cs.skip_ratio =
      c.in_range("skip_ratio", 0.1, 0.0, 10.0, "diffusion length / particle spacing below which auto skips");
  cs.viscous_heating = c.boolean("viscous_heating", true);
  c.finish();
  double previous = 0.0;
  for (auto& p : root.tables("phase")) {
    PhaseSpec ph;
    ph.line = p.line();
    ph.name = p.string("name", "phase" + std::to_string(cs.phases.size()));
    ph.end_time = p.positive("end_time", std::nullopt, "s, absolute time at the end of the phase");
    if (!(ph.end_time > previous))
      p.fail("end_time", Reader::num(ph.end_time),
             "expected a time after the previous phase's end (" + Reader::num(previous) + " s)");
    ph.mechanics = p.boolean("mechanics", true);
    ph.kinetic_fraction = p.in_range("kinetic_fraction", 0.0, 0.0, 1.0, "of the initial kinetic energy, 0 = off");
    if (!ph.mechanics && p.has("kinetic_fraction"))
      p.fail("kinetic_fraction", "", "only a mechanics phase can end on its kinetic energy");
    ph.output_interval = p.non_negative("output_interval", 0.0, "s, 0 = output.interval");
    if (ph.output_interval > 0.0 && (ph.end_time - previous) / ph.output_interval > 1e5)
      p.fail("output_interval", Reader::num(ph.output_interval), "gives more than 1e5 snapshots in this phase");
    p.finish();
    previous = ph.end_time;
    cs.phases.push_back(ph);
  }
  if (!cs.phases.empty()) {
    if (!cs.phases.front().mechanics)
      throw ConfigError("phase.0.mechanics", "false", "the first phase must run the mechanics", sc.file,
                        cs.phases.front().line);
    sc.end_time = cs.phases.back().end_time;
  }
  if (coupled && cs.phases.empty()) cs.phases.push_back(PhaseSpec{"impact", sc.end_time, true, 0.0, 0.0, 0});
  if (cs.conduction == ConductionMode::Off)
    for (std::size_t i = 0; i < cs.phases.size(); ++i)
      if (!cs.phases[i].mechanics)
        throw ConfigError("phase." + std::to_string(i) + ".mechanics", "false",
                          "a cooling phase conducts heat: it needs coupling.conduction = \"auto\" or \"on\"", sc.file,
                          cs.phases[i].line);
}

/// A symmetry wall cuts the bodies its plane crosses: each keeps the lattice points on
/// the normal's side, and the wall's mirror ghosts stand in for the rest. So that the
/// mirrored model is the body the file describes, the plane must be one of the body's own
/// symmetry planes (through its centre, normal to a lattice axis) and lie between two
/// lattice rows (an even number of cells across it): then the ghosts sit exactly on the
/// lattice points cut away. Returns why not, or nothing (the cuts added).
std::optional<std::string> cut_bodies(Scene& sc, const Wall<3>& wall) {
  if (!wall.symmetry) return std::nullopt;
  const std::array<double, 3> p{wall.point[0], wall.point[1], wall.point[2]};
  const std::array<double, 3> n{wall.normal[0], wall.normal[1], wall.normal[2]};
  auto side = [&](const std::array<double, 3>& x) {
    return (x[0] - p[0]) * n[0] + (x[1] - p[1]) * n[1] + (x[2] - p[2]) * n[2];
  };
  for (BodySpec& b : sc.bodies) {
    bool crosses = false;
    b.for_each_kept_point([&](const std::array<double, 3>& x) { return !(crosses = side(x) <= 0.0); });
    if (!crosses) continue;
    const std::string who =
        "symmetry wall '" + wall.name + "' cuts body '" + b.name + "' (line " + std::to_string(b.line) + "): ";
    const auto axes = b.lattice_axes();
    const auto d = b.spacing();
    int a = -1;
    for (int k = 0; k < sc.dimension; ++k)
      if (std::abs(std::abs(axes[k][0] * n[0] + axes[k][1] * n[1] + axes[k][2] * n[2]) - 1.0) <= 1e-12) a = k;
    if (a < 0) return who + "its plane must be normal to one of the body's lattice axes";
    std::array<double, 3> centre = b.base;  // sphere
    if (b.shape == BodySpec::Shape::Box)
      for (int k = 0; k < 3; ++k) centre[k] = b.min[k] + 0.5 * b.size[k];
    if (b.shape == BodySpec::Shape::Cylinder)
      for (int k = 0; k < 3; ++k) centre[k] = b.base[k] + 0.5 * b.length * b.axis[k];
    if (b.is_annulus()) centre = {b.min[0] + 0.5 * b.size[0], b.min[1] + 0.5 * b.size[1], 0.0};
    if (!(std::abs(side(centre)) <= 1e-9 * d[a]))
      return who + "its plane must pass through the body's centre (" + Reader::num(centre[0]) + ", " +
             Reader::num(centre[1]) + ", " + Reader::num(centre[2]) +
             ") m, a plane of the body's own symmetry; it is " + Reader::num(std::abs(side(centre))) + " m away";
    double nearest = 1e300;
    b.for_each_kept_point([&](const std::array<double, 3>& x) {
      nearest = std::min(nearest, std::abs(side(x)));
      return true;
    });
    if (!(std::abs(nearest - 0.5 * d[a]) <= 1e-6 * d[a]))
      return who +
             "it must lie between two lattice rows, half a spacing from each (give the body an even number "
             "of cells across it): the nearest lattice points are " +
             Reader::num(nearest) + " m from it, the spacing is " + Reader::num(d[a]) + " m";
    b.cuts.push_back({p, n});
  }
  return std::nullopt;
}

Scene read_scene(const toml::table& doc, Source& src) {
  Scene sc;
  sc.file = src.file;
  Reader root(doc, "", src, 1);

  Reader scene = root.table("scene");
  sc.name = scene.string("name", "scene");
  sc.description = scene.string("description", "");
  // What the coordinates mean: plane strain (x, y), axisymmetric (r, z) or 3D (x, y, z).
  // scene.dimension = 3 is the older spelling of geometry = "3d".
  if (scene.has("geometry")) {
    const std::string g = scene.string("geometry", "plane_strain");
    if (g != "plane_strain" && g != "axisymmetric" && g != "3d")
      scene.fail("geometry", '"' + g + '"', "expected one of: plane_strain, axisymmetric, 3d");
    sc.mechanics.geometry = g == "axisymmetric" ? Geometry::Axisymmetric
                            : g == "3d"         ? Geometry::ThreeD
                                                : Geometry::PlaneStrain;
  }
  {
    const bool three = sc.mechanics.geometry == Geometry::ThreeD;
    sc.dimension = static_cast<int>(scene.integer("dimension", three ? 3 : 2, 2, 3));
    if (scene.has("dimension") && scene.has("geometry") && (sc.dimension == 3) != three)
      scene.fail("dimension", std::to_string(sc.dimension),
                 "contradicts scene.geometry (\"3d\" is dimension 3; plane_strain and axisymmetric are 2)");
    if (sc.dimension == 3) sc.mechanics.geometry = Geometry::ThreeD;
  }
  sc.physics = scene.choice<Physics>("physics", Physics::Mechanics,
                                     {{"mechanics", Physics::Mechanics},
                                      {"thermal", Physics::Thermal},
                                      {"thermomechanical", Physics::ThermoMechanical}});
  // With [[phase]] blocks the last phase's end ends the run.
  const bool phased = root.has("phase");
  if (phased && scene.has("end_time"))
    scene.fail("end_time", "", "not used when [[phase]] blocks are given: the last phase's end_time ends the run");
  sc.end_time = phased ? 0.0 : scene.positive("end_time", std::nullopt, "s");
  sc.max_steps = scene.integer("max_steps", 10'000'000, 1, 2'000'000'000);
  const bool axisymmetric = sc.mechanics.geometry == Geometry::Axisymmetric;
  const bool three_d = sc.dimension == 3;
  // A 3D scene whose bodies are written in (r, z), two components, as an axisymmetric
  // scene's: read as one, then revolved about the y axis (the Taylor cases run both ways
  // with --set scene.geometry=3d). The first body's `min` decides; the rest must agree.
  {
    const toml::node* bodies_node = doc.get("body");
    const toml::array* arr = bodies_node ? bodies_node->as_array() : nullptr;
    const toml::table* first = arr && !arr->empty() ? (*arr)[0].as_table() : nullptr;
    const toml::node* min_node = first ? first->get("min") : nullptr;
    const toml::array* min_arr = min_node ? min_node->as_array() : nullptr;
    sc.revolved = three_d && min_arr && min_arr->size() == 2;
  }
  // Revolved: the whole solid, or the half or quarter behind symmetry planes through the
  // axis (4x fewer particles for the same answer: the planes' mirror ghosts are the rest).
  if (scene.has("revolve") && !sc.revolved)
    scene.fail("revolve", '"' + scene.string("revolve", "full") + '"',
               "not used: only a 3D scene written in (r, z) is revolved (scene.geometry = \"3d\" with "
               "two-component bodies)");
  sc.revolve = scene.choice<Scene::Revolve>(
      "revolve", Scene::Revolve::Full,
      {{"full", Scene::Revolve::Full}, {"half", Scene::Revolve::Half}, {"quarter", Scene::Revolve::Quarter}});
  // (r, z) coordinates: axisymmetric, or revolved into 3D.
  const bool rz = axisymmetric || sc.revolved;
  // The plane x = 0 with the material on x > 0 (`normal` a unit vector): an (r, z)
  // scene's axis, for the mechanics walls and the thermal mirrors alike.
  auto is_axis_plane = [](const auto& point, const auto& normal) {
    return std::abs(point[0]) <= 1e-12 && std::abs(normal[0] - 1.0) <= 1e-12;
  };
  // Components of every position, size and velocity in the file.
  const int nv = three_d && !sc.revolved ? 3 : 2;
  scene.finish();

  // A thermal scene has no mechanics: its keys are refused, never ignored.
  const bool thermal_only = sc.physics == Physics::Thermal;
  for (const char* key : {"mechanics", "wall"})
    if (thermal_only && root.has(key))
      root.fail(key, "",
                "not used by a thermal scene (no mechanics): remove it, or set scene.physics = "
                "\"thermomechanical\"");
  Reader sph = root.table("sph");
  if (thermal_only)
    for (const char* key : {"skin", "reorder_every"})
      if (sph.has(key)) sph.fail(key, "", "not used by a thermal scene (its particles do not move)");
  auto& mo = sc.mechanics;
  {
    const std::string k = sph.string("kernel", "cubic_spline");
    if (!parse_kernel_kind(k, mo.kernel))
      sph.fail("kernel", '"' + k + '"',
               "expected one of: cubic_spline, quadratic_spline, gaussian, super_gaussian, wendland_c2, wendland_c4");
  }
  mo.h_factor = sph.in_range("h_factor", 1.3, 0.8, 3.0, "h / particle spacing");
  mo.skin = sph.in_range("skin", 0.1, 0.0, 1.0, "fraction of the support radius");
  mo.reorder_every = static_cast<int>(sph.integer("reorder_every", 20, 0, 1'000'000));
  // (set to 0 below for the total-Lagrangian scheme: its rows are its reference rows)
  sc.resolution = sph.in_range("resolution", 1.0, 0.05, 20.0, "multiplier of the cells per axis");
  sph.finish();

  Reader mech = root.table("mechanics");
  mo.density =
      mech.choice<DensityMode>("density", DensityMode::Continuity,
                               {{"continuity", DensityMode::Continuity}, {"summation", DensityMode::Summation}});
  mo.contact = mech.choice<ContactMode>("contact", ContactMode::Unilateral,
                                        {{"unilateral", ContactMode::Unilateral}, {"fused", ContactMode::Fused}});
  mo.formulation = mech.choice<Formulation>(
      "formulation", Formulation::UpdatedLagrangian,
      {{"updated_lagrangian", Formulation::UpdatedLagrangian}, {"total_lagrangian", Formulation::TotalLagrangian}});
  const bool total_lagrangian = mo.formulation == Formulation::TotalLagrangian;
  if (!total_lagrangian && mech.has("hourglass"))
    mech.fail("hourglass", "",
              "only the total-Lagrangian scheme takes it (mechanics.formulation = \"total_lagrangian\")");
  mo.total_lagrangian.hourglass =
      mech.in_range("hourglass", TotalLagrangianOptions{}.hourglass, 0.0, 100.0, "dimensionless, times E");
  if (total_lagrangian) {
    // What the reference sums replace (the neighbour list and its kernels, the density
    // equation, the correction, the tensile-instability remedies) and what they do not have yet.
    for (const char* key : {"kernel_correction", "xsph", "density", "contact"})
      if (mech.has(key))
        mech.fail(key, "",
                  "not used by the total-Lagrangian scheme (its gradient is corrected, its density is rho0 / det F, "
                  "its bodies meet only through walls): remove it");
    if (mo.geometry == Geometry::Axisymmetric)
      mech.fail("formulation", "\"total_lagrangian\"", "not available in axisymmetric scenes (no hoop terms)");
    if (sph.has("skin") || sph.has("reorder_every"))
      sph.fail(sph.has("skin") ? "skin" : "reorder_every", "",
               "not used by the total-Lagrangian scheme (its neighbours are fixed at t = 0)");
    mo.reorder_every = 0;
  }
  mo.kernel_correction = mech.boolean("kernel_correction", false);
  mo.xsph_epsilon = mech.in_range("xsph", 0.0, 0.0, 1.0, "XSPH epsilon, dimensionless");
  mo.cfl = mech.in_range("cfl", 0.3, 1e-3, 1.0, "dimensionless");
  mo.cfl_acceleration = mech.in_range("cfl_acceleration", 0.25, 1e-3, 1.0, "dimensionless");
  mo.dt_floor = mech.positive("dt_floor", 1e-14, "s");
  mo.max_density_ratio = mech.in_range("max_density_ratio", 3.0, 1.001, 100.0, "dimensionless");
  mo.max_energy_drift = mech.in_range("max_energy_drift", 0.05, 1e-9, 1e6, "fraction of the initial energy");
  {
    Reader av = mech.table("artificial_viscosity");
    const ArtificialViscosity viscosity_defaults;  // the defaults live in mechanics/options.hpp
    mo.viscosity.alpha = av.in_range("alpha", viscosity_defaults.alpha, 0.0, 10.0, "dimensionless");
    mo.viscosity.beta = av.in_range("beta", viscosity_defaults.beta, 0.0, 20.0, "dimensionless");
    mo.viscosity.eta = av.in_range("eta", viscosity_defaults.eta, 1e-4, 1.0, "fraction of h");
    mo.viscosity.switch_kind = av.choice<ViscositySwitch>(
        "switch", viscosity_defaults.switch_kind,
        {{"morris_monaghan", ViscositySwitch::MorrisMonaghan}, {"constant", ViscositySwitch::Constant}});
    if (!mo.viscosity.switched())
      for (const char* key : {"alpha_min", "decay"})
        if (av.has(key)) av.fail(key, "", "not used with switch = \"constant\" (set switch = \"morris_monaghan\")");
    // The switch's default floor 0.2 (or alpha, if lower). Measured on bar_wall (switch,
    // artificial stress on closer pairs): without a floor the 19 200-particle run drifted
    // 4.8%; with 0.1 the 76 800-particle face widened 1.4% past the FE reference; with 0.2
    // it is within 0.3% of it from 1200 to 19 200 particles, but no floor up to 0.5 converges
    // in two_bars (why the default is switch = "constant"; README, Measured).
    mo.viscosity.alpha_min = av.in_range("alpha_min", std::min(viscosity_defaults.alpha_min, mo.viscosity.alpha), 0.0,
                                         10.0, "dimensionless, floor of the switch");
    mo.viscosity.decay = av.in_range("decay", viscosity_defaults.decay, 1e-3, 10.0, "decay rate in units of c/h");
    mo.viscosity.balsara = av.boolean("balsara", viscosity_defaults.balsara);
    if (mo.viscosity.switched()) {
      if (!(mo.viscosity.alpha > 0.0))
        av.fail("alpha", Reader::num(mo.viscosity.alpha),
                "expected alpha > 0 with switch = \"morris_monaghan\" (alpha is the switch's ceiling; "
                "switch = \"constant\" for no viscosity)");
      if (mo.viscosity.alpha_min > mo.viscosity.alpha)
        av.fail("alpha_min", Reader::num(mo.viscosity.alpha_min),
                "expected alpha_min <= alpha = " + Reader::num(mo.viscosity.alpha));
    }
    av.finish();

    Reader as = mech.table("artificial_stress");
    // "auto" (the default): off in axisymmetric scenes, 0.3 in plane strain and 3D. In
    // (r, z) the particles are rings: the hoop stretching that makes a 3D rim's particles
    // clump and part (the tensile instability: measured, a revolved Taylor bar's rim
    // breaks into radial fingers without it) is a continuum term there, and the artificial
    // stress has no hoop component; measured on taylor_copper with 0.3: unstable at 24.8 us
    // at 2 592 rings, 15% of the internal energy its own work at 10 368.
    const bool as_auto = !as.has("epsilon") || as.string_or_number("epsilon") == "auto";
    if (total_lagrangian) {
      if (!as_auto || as.has("exponent") || as.has("onset"))
        as.fail(as.has("epsilon")    ? "epsilon"
                : as.has("exponent") ? "exponent"
                                     : "onset",
                "",
                "not used by the total-Lagrangian scheme (no pair enters or leaves a kernel, so there is no tensile "
                "instability to damp): remove mechanics.artificial_stress");
      mo.artificial_stress.epsilon = 0.0;
      mo.artificial_stress.reason = "auto: off in the total-Lagrangian scheme (fixed neighbours)";
    } else if (as_auto) {
      const bool rings = mo.geometry == Geometry::Axisymmetric;
      mo.artificial_stress.epsilon = rings ? 0.0 : 0.3;
      mo.artificial_stress.reason = rings ? "auto: off in (r, z), where the hoop stress is a continuum term"
                                          : "auto: 0.3 where particles carry the tension";
    } else {
      mo.artificial_stress.epsilon = as.in_range("epsilon", std::nullopt, 0.0, 1.0, "dimensionless, or \"auto\"");
      mo.artificial_stress.reason = "chosen in the scene";
    }
    mo.artificial_stress.exponent = as.in_range("exponent", 4.0, 1.0, 12.0, "dimensionless");
    mo.artificial_stress.onset = as.choice<ArtificialStressOnset>(
        "onset", ArtificialStress{}.onset,
        {{"spacing", ArtificialStressOnset::Spacing}, {"closer", ArtificialStressOnset::Closer}});
    as.finish();
    // Measured: the switch without a floor next to the artificial stress blows up bar_wall
    // (energy drift 760%): the undamped artificial stress pumps energy into the particles.
    if (mo.viscosity.switched() && mo.viscosity.alpha_min == 0.0 && mo.artificial_stress.epsilon > 0.0)
      av.fail("alpha_min", "0",
              "expected alpha_min > 0 with the switch and mechanics.artificial_stress.epsilon > 0 (without a floor the "
              "undamped artificial stress pumps energy in; bar_wall ran with 0.1-0.3), or set "
              "mechanics.artificial_stress.epsilon = 0");
    Reader ah = mech.table("artificial_heat");
    mo.artificial_heat.g1 = ah.in_range("g1", 0.0, 0.0, 10.0, "dimensionless");
    mo.artificial_heat.g2 = ah.in_range("g2", 0.0, 0.0, 10.0, "dimensionless");
    ah.finish();
  }
  mech.finish();

  std::map<std::string, int> material_index;
  read_coupling(root, sc);  // before the materials: whether the scene conducts decides their keys
  auto mats = root.tables("material");
  if (mats.empty()) root.fail("material", "", "at least one [[material]] is required");
  for (auto& m : mats) {
    ThermalMaterial tm;
    sc.materials.push_back(read_material(m, sc.physics, sc.coupling.conduction != ConductionMode::Off, tm));
    sc.thermal_materials.push_back(tm);
    if (material_index.count(sc.materials.back().name))
      m.fail("name", sc.materials.back().name, "duplicate material name");
    material_index[sc.materials.back().name] = static_cast<int>(sc.materials.size()) - 1;
  }

  bool temperature_matters = sc.physics != Physics::Mechanics;
  for (const auto& m : sc.materials) temperature_matters |= m.temperature_dependent_strength();
  std::map<std::string, int> body_index;
  auto bodies = root.tables("body");
  if (bodies.empty()) root.fail("body", "", "at least one [[body]] is required (zero particles)");
  for (auto& b : bodies) {
    BodySpec spec;
    spec.line = b.line();
    spec.name = b.string("name", "body" + std::to_string(sc.bodies.size()));
    const std::string mat = b.string("material", std::nullopt);
    if (!material_index.count(mat)) {
      std::string list;
      for (const auto& [n, i] : material_index) list += (list.empty() ? "" : ", ") + n;
      b.fail("material", '"' + mat + '"', "no such material; defined: " + list);
    }
    spec.material = material_index[mat];
    const std::string shape = b.string("shape", "box");
    if (shape != "box" && shape != "cylinder" && shape != "sphere")
      b.fail("shape", '"' + shape + '"', "expected one of: box, cylinder, sphere");
    if (shape != "box" && nv != 3)
      b.fail("shape", '"' + shape + '"',
             three_d ? "a revolved (r, z) scene's bodies are boxes in (r, z) (from r = 0 they revolve to cylinders)"
                     : shape + " bodies are for 3D scenes (scene.geometry = \"3d\"); a 2D body is a box");
    // Integers >= 1 per lattice axis, times sph.resolution.
    auto read_cells = [&](int n, const std::string& what) {
      const auto cells = b.vec("cells", std::nullopt, what, n);
      std::array<int, 3> out{1, 1, 1};
      for (int d = 0; d < n; ++d) {
        const double c = cells[d];
        if (!(c >= 1 && c == std::floor(c) && c < 1e6))
          b.fail("cells", Reader::num(c),
                 "expected " + std::to_string(n) + " integers >= 1 (" + what + "); zero particles is not a body");
        out[d] = static_cast<int>(std::lround(c * sc.resolution));
        if (out[d] < 1) b.fail("cells", "", "sph.resolution leaves zero particles on an axis");
      }
      return out;
    };
    if (shape == "cylinder") {
      spec.shape = BodySpec::Shape::Cylinder;
      spec.base = b.vec("base", std::nullopt, "m: centre of the first end face", 3);
      const auto axis = b.vec("axis", std::nullopt, "direction from the base along the cylinder", 3);
      const double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
      if (!(len > 0.0)) b.fail("axis", "", "expected a non-zero vector");
      for (int d = 0; d < 3; ++d) spec.axis[d] = axis[d] / len;
      spec.length = b.positive("length", std::nullopt, "m");
      spec.radius = b.positive("radius", std::nullopt, "m");
      spec.inner_radius = b.non_negative("inner_radius", 0.0, "m, 0 = solid");
      if (!(spec.inner_radius < spec.radius))
        b.fail("inner_radius", Reader::num(spec.inner_radius),
               "expected < radius (" + Reader::num(spec.radius) + " m)");
      const auto c = read_cells(2, "particles across the outer diameter and along the axis");
      spec.cells = {c[0], c[0], c[1]};
      // Bounding box: the end discs' extents, R sqrt(1 - a_d^2) about each end.
      for (int d = 0; d < 3; ++d) {
        const double lateral = spec.radius * std::sqrt(std::max(0.0, 1.0 - spec.axis[d] * spec.axis[d]));
        const double end = spec.base[d] + spec.length * spec.axis[d];
        spec.min[d] = std::min(spec.base[d], end) - lateral;
        spec.size[d] = std::abs(end - spec.base[d]) + 2.0 * lateral;
      }
      for (int d = 0; d < 3; ++d)
        if (!(std::abs(spec.min[d]) < 1e6 && spec.size[d] < 1e6))
          b.fail("base", "", "expected a body within 1e6 m of the origin");
    } else if (shape == "sphere") {
      spec.shape = BodySpec::Shape::Sphere;
      spec.base = b.vec("center", std::nullopt, "m", 3);
      spec.radius = b.positive("radius", std::nullopt, "m");
      const auto c = read_cells(1, "particles across the diameter");
      spec.cells = {c[0], c[0], c[0]};
      for (int d = 0; d < 3; ++d) {
        spec.min[d] = spec.base[d] - spec.radius;
        spec.size[d] = 2.0 * spec.radius;
        if (!(std::abs(spec.min[d]) < 1e6 && spec.size[d] < 1e6))
          b.fail("center", "", "expected a body within 1e6 m of the origin");
      }
    } else {
      spec.min = b.vec("min", std::nullopt, "m", nv);
      spec.size = b.vec("size", std::nullopt, "m", nv);
      for (int d = 0; d < nv; ++d)
        if (!(spec.size[d] > 0)) b.fail("size", "", "expected every extent > 0 (m)");
      for (int d = 0; d < nv; ++d)
        if (!(std::abs(spec.min[d]) < 1e6 && spec.size[d] < 1e6))
          b.fail(std::abs(spec.min[d]) < 1e6 ? "size" : "min", "", "expected a body within 1e6 m of the origin");
      spec.cells = read_cells(nv, "particles per axis");
    }
    {
      const auto d = spec.spacing();
      const bool round = spec.shape != BodySpec::Shape::Box;
      for (int k = 0; k < (round ? 3 : nv); ++k)
        if (!(d[k] >= 1e-9))
          b.fail(
              round ? "cells" : "size", Reader::num(d[k]),
              "gives a particle spacing of " + Reader::num(d[k]) + " m; expected >= 1e-9 m (a continuum, not atoms)");
    }
    if (rz && spec.min[0] < 0.0)
      b.fail("min", "[" + Reader::num(spec.min[0]) + ", " + Reader::num(spec.min[1]) + "]",
             "an axisymmetric body lies at r = x >= 0 (the axis is x = 0)");
    if (b.has("annulus")) {
      if (thermal_only) b.fail("annulus", "", "annulus bodies are for mechanics scenes (a thermal body is a box)");
      if (rz) b.fail("annulus", "", "not for axisymmetric scenes (it would be a torus); use a box");
      if (three_d) b.fail("annulus", "", "not for 3D scenes: use shape = \"cylinder\" with inner_radius");
      spec.annulus = b.pair("annulus", std::nullopt, "m: inner and outer radius about the box centre");
      const double fit = 0.5 * std::min(spec.size[0], spec.size[1]) * (1.0 + 1e-12);
      if (!(spec.annulus[0] >= 0.0 && spec.annulus[0] < spec.annulus[1] && spec.annulus[1] <= fit))
        b.fail("annulus", "[" + Reader::num(spec.annulus[0]) + ", " + Reader::num(spec.annulus[1]) + "]",
               "expected 0 <= r_in < r_out <= half the box's smaller side (" + Reader::num(fit) + " m)");
      // Counted only where the particle-count guard below can pass (a mistyped `cells` must not spin).
      const bool countable = spec.lattice_count() <= 2'000'000'000LL;
      const std::int64_t kept = countable ? spec.particle_count() : 1;
      if (kept == 0) b.fail("annulus", "", "keeps no lattice point: zero particles is not a body");
    }
    if (spec.shape != BodySpec::Shape::Box && spec.lattice_count() <= 2'000'000'000LL && spec.particle_count() == 0)
      b.fail("cells", "", "the " + shape + " keeps no lattice point: zero particles is not a body");
    if (thermal_only && b.has("velocity")) b.fail("velocity", "", "not used by a thermal scene (particles are fixed)");
    spec.velocity = b.vec("velocity", std::array<double, 3>{0.0, 0.0, 0.0}, "m/s", nv);
    if (!(std::hypot(spec.velocity[0], spec.velocity[1], spec.velocity[2]) <= 1e5))
      b.fail("velocity", "", "expected a speed <= 1e5 m/s");
    if (sc.revolved && spec.velocity[0] != 0.0)
      b.fail("velocity", "[" + Reader::num(spec.velocity[0]) + ", " + Reader::num(spec.velocity[1]) + "]",
             "a revolved (r, z) scene's bodies move along the axis only (v_r = 0)");
    if (!temperature_matters && b.has("temperature"))
      b.fail("temperature", "",
             "not used: this isothermal mechanics scene has no temperature-dependent strength (set scene.physics = "
             "\"thermomechanical\" to heat it)");
    spec.temperature = b.positive("temperature", 293.15, "K");
    if (body_index.count(spec.name)) b.fail("name", spec.name, "duplicate body name");
    body_index[spec.name] = static_cast<int>(sc.bodies.size());
    b.finish();
    sc.bodies.push_back(spec);
  }
  // Revolved: each (r, z) box becomes a cylinder about the y axis (a tube if it starts
  // at r > 0) with the same spacing across and along; positions (r, z) are (x, y, 0).
  // Before the particle count: the 3D bodies are what the guards and the solver count.
  if (sc.revolved)
    for (auto& spec : sc.bodies) {
      const double r0 = spec.min[0], r1 = spec.min[0] + spec.size[0], dr = spec.size[0] / spec.cells[0];
      if (!(2.0 * r1 / dr < 1e6))
        throw ConfigError("body." + std::to_string(&spec - sc.bodies.data()) + ".cells", "",
                          "revolved into 3D this body needs " + Reader::num(2.0 * r1 / dr) +
                              " lattice points across its diameter (its r spacing against its outer radius); "
                              "expected fewer than 1e6",
                          src.file, spec.line);
      const int across = static_cast<int>(std::lround(2.0 * r1 / dr));
      spec.shape = BodySpec::Shape::Cylinder;
      spec.base = {0.0, spec.min[1], 0.0};
      spec.axis = {0.0, 1.0, 0.0};
      spec.length = spec.size[1];
      spec.radius = r1;
      spec.inner_radius = r0;
      spec.cells = {across, across, spec.cells[1]};
      spec.min = {-r1, spec.min[1], -r1};
      spec.size = {2.0 * r1, spec.length, 2.0 * r1};
    }

  // Particle count in 64 bits, and the memory it needs against this machine's.
  const std::int64_t total_particles = [&] {
    std::int64_t total = 0;
    for (const auto& b : sc.bodies) total += b.lattice_count();
    return total;
  }();
  {
    const std::int64_t total = total_particles;
    // ~2 KB per particle: fields (~0.6 KB), ~26 neighbour entries with kernel values
    // and gradients (~0.9 KB), the conduction matrix row and solver vectors (~0.5 KB).
    // 3D: ~100 neighbour entries; measured peak 8.7-10.5 KB per particle from 1.7e4 to
    // 1.05e6 particles (bench/taylor_bars.py --scaling).
    const double bytes_per_particle = sc.dimension == 3 ? 10240.0 : 2048.0;
    const double need = static_cast<double>(total) * bytes_per_particle;
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    const double have = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
    if (total > 2'000'000'000 || (have > 0.0 && need > 0.8 * have)) {
      std::ostringstream why;
      why << total << " particles in all need about " << need / 1e9 << " GB (" << bytes_per_particle / 1024.0
          << " KB each); this machine has " << have / 1e9 << " GB (limit 80%, and at most 2e9 particles)";
      throw ConfigError("body.cells", "", why.str(), src.file, sc.bodies.back().line);
    }
  }
  // The particles the bodies keep (the guard above bounded the lattices).
  const std::int64_t kept_particles = [&] {
    std::int64_t total = 0;
    for (const auto& b : sc.bodies) total += b.particle_count();
    return total;
  }();
  // Overlapping bodies: boxes whose interiors intersect; with a cylinder, bounding boxes
  // that intersect and a lattice point of one strictly inside the other.
  for (std::size_t i = 0; i < sc.bodies.size(); ++i)
    for (std::size_t j = i + 1; j < sc.bodies.size(); ++j) {
      const auto &a = sc.bodies[i], &b = sc.bodies[j];
      bool overlap = true;
      for (int d = 0; d < sc.dimension; ++d) {
        const double lo = std::max(a.min[d], b.min[d]);
        const double hi = std::min(a.min[d] + a.size[d], b.min[d] + b.size[d]);
        const double tol = 1e-9 * std::max(a.size[d], b.size[d]);
        if (hi - lo <= tol) overlap = false;
      }
      const bool round = a.shape != BodySpec::Shape::Box || b.shape != BodySpec::Shape::Box;
      if (overlap && round) {
        auto inside = [&](const BodySpec& of, const BodySpec& in) {
          bool found = false;
          of.for_each_kept_point(
              [&](const std::array<double, 3>& x) { return !(found = in.contains(x, sc.dimension, 0.0)); });
          return found;
        };
        overlap = inside(a, b) || inside(b, a);
      }
      if (overlap)
        throw ConfigError(
            "body." + std::to_string(j) + ".min", "body '" + b.name + "'",
            "overlaps body '" + a.name + "' (line " + std::to_string(a.line) + "): bodies must not share volume",
            src.file, b.line);
    }

  for (auto& w : root.tables("wall")) {
    Wall<3> wall;
    wall.name = w.string("name", "wall" + std::to_string(sc.walls.size()));
    const std::string kind = w.string("kind", "ghost");
    if (kind == "ghost")
      wall.kind = WallKind::Ghost;
    else if (kind == "repulsive")
      wall.kind = WallKind::Repulsive;
    else if (kind == "kinematic")
      wall.kind = WallKind::Kinematic;
    else if (kind == "symmetry") {
      wall.kind = WallKind::Ghost;
      wall.symmetry = true;
    } else
      w.fail("kind", '"' + kind + '"', "expected one of: ghost, repulsive, kinematic, symmetry");
    const auto pt = w.vec("point", std::nullopt, "m", nv);
    const auto nr = w.vec("normal", std::nullopt, "unit vector into the material", nv);
    const double len = std::hypot(nr[0], nr[1], nr[2]);
    if (!(len > 0.0)) w.fail("normal", "", "expected a non-zero vector");
    wall.point = Vec<3>(pt[0], pt[1], pt[2]);
    wall.normal = Vec<3>(nr[0] / len, nr[1] / len, nr[2] / len);
    wall.slip = kind == "symmetry" ? true : w.boolean("slip", true);
    if (kind == "symmetry" && w.has("slip")) w.fail("slip", "", "a symmetry plane is always free-slip; remove the key");
    if (kind == "kinematic" && !wall.slip)
      w.fail("slip", "false", "a kinematic wall is frictionless (it constrains the normal velocity only)");
    wall.strength = w.non_negative("strength", 0.0, "m^2/s^2, 0 = (0.1 c)^2");
    wall.range = w.non_negative("range", 0.0, "m, 0 = half the particle spacing");
    if (wall.kind != WallKind::Repulsive && (w.has("strength") || w.has("range")))
      w.fail(w.has("strength") ? "strength" : "range", "", "only a repulsive wall takes strength and range");
    // The axis of an axisymmetric scene is a symmetry plane the reader adds (below); a
    // wall on it is that plane or an error.
    const bool on_axis = rz && is_axis_plane(wall.point, wall.normal);
    if (on_axis && !wall.symmetry)
      w.fail("kind", '"' + kind + '"',
             "a wall on the axis (x = 0, normal [1, 0]) of an axisymmetric scene must be kind = \"symmetry\" "
             "(or leave it out: the axis is added as one)");
    // The total-Lagrangian ghost wall is a unilateral mirror (update_mirror_contacts): its
    // images slip by construction.
    const bool tl_ghost = sc.mechanics.formulation == Formulation::TotalLagrangian && kind == "ghost";
    if (tl_ghost && !wall.slip)
      w.fail("slip", "false", "a total-Lagrangian ghost wall is frictionless (its images mirror the velocity)");
    // How it lets go: the body as a whole at lift-off ("body"), or each column of the face
    // where its push turns into a pull while it moves away ("local").
    if (w.has("release") && !tl_ghost)
      w.fail("release", "", "only a total-Lagrangian ghost wall takes release (\"body\" or \"local\")");
    wall.local_release = tl_ghost && w.choice<bool>("release", false, {{"body", false}, {"local", true}});
    if (axisymmetric && wall.kind == WallKind::Repulsive)
      w.fail("kind", "\"repulsive\"", "axisymmetric scenes take ghost, kinematic or symmetry walls");
    // Revolved into 3D, a wall is a plane normal to the axis (y = const); the axis plane
    // itself is not a wall in 3D.
    if (sc.revolved && !on_axis && !(std::abs(std::abs(wall.normal[1]) - 1.0) <= 1e-12))
      w.fail("normal", "[" + Reader::num(nr[0]) + ", " + Reader::num(nr[1]) + "]",
             "a revolved (r, z) scene's walls are normal to the axis ([0, 1] or [0, -1]): any other plane would "
             "revolve to a cone");
    w.finish();
    if (sc.revolved && on_axis) continue;
    if (const auto why = cut_bodies(sc, wall)) w.fail("point", "", *why);
    sc.walls.push_back(wall);
  }
  // A revolved half or quarter: symmetry planes through the axis (the y axis), x = 0 and
  // z = 0, cutting every body built from the axis.
  if (sc.revolve != Scene::Revolve::Full) {
    std::vector<std::pair<std::string, Vec<3>>> planes{{"symmetry_z", Vec<3>(0.0, 0.0, 1.0)}};
    if (sc.revolve == Scene::Revolve::Quarter) planes.insert(planes.begin(), {"symmetry_x", Vec<3>(1.0, 0.0, 0.0)});
    for (const auto& [name, normal] : planes) {
      Wall<3> plane;
      plane.name = name;
      plane.normal = normal;
      plane.kind = WallKind::Ghost;
      plane.symmetry = true;
      plane.slip = true;
      if (const auto why = cut_bodies(sc, plane)) scene.fail("revolve", "", *why);
      sc.walls.push_back(plane);
    }
  }
  if (axisymmetric) {
    bool has_axis = false;
    for (const auto& w : sc.walls) has_axis |= w.symmetry && is_axis_plane(w.point, w.normal);
    if (!has_axis) {
      Wall<3> axis;
      axis.name = "axis";
      axis.point = Vec<3>(0.0, 0.0, 0.0);
      axis.normal = Vec<3>(1.0, 0.0, 0.0);
      axis.kind = WallKind::Ghost;
      axis.symmetry = true;
      axis.slip = true;
      sc.walls.push_back(axis);
    }
  }
  for (auto& p : root.tables("probe")) {
    ProbeSpec probe;
    probe.line = p.line();
    probe.name = p.string("name", std::nullopt);
    if (probe.name.empty() || probe.name.find_first_of(",\"\n\r\t ") != std::string::npos)
      p.fail("name", '"' + probe.name + '"',
             "expected a non-empty name without commas, quotes or white space (it heads CSV columns)");
    const std::string body = p.string("body", std::nullopt);
    if (!body_index.count(body)) p.fail("body", '"' + body + '"', "no such body");
    probe.body = body_index[body];
    probe.position = p.vec("position", std::nullopt, "m", nv);
    p.finish();
    sc.probes.push_back(probe);
  }

  {
    if (sc.physics == Physics::Mechanics && root.has("thermal"))
      root.fail("thermal", "",
                "not used by an isothermal mechanics scene: set scene.physics = \"thermal\" or "
                "\"thermomechanical\", or remove the table");
    Reader th = root.table("thermal");
    auto& so = sc.thermal.solver;
    // "auto" (the default) is resolved below from the particle count and physics.
    so.kind = th.choice<HeatSolverKind>("solver", HeatSolverKind::Auto,
                                        {{"auto", HeatSolverKind::Auto},
                                         {"cvode_klu", HeatSolverKind::CvodeKlu},
                                         {"cvode_cholmod", HeatSolverKind::CvodeCholmod},
                                         {"cvode_spgmr", HeatSolverKind::CvodeSpgmr},
                                         {"cvode_pcg", HeatSolverKind::CvodePcg},
                                         {"explicit", HeatSolverKind::Explicit}});
    so.relative_tolerance = th.in_range("relative_tolerance", 1e-6, 1e-12, 1e-1, "dimensionless");
    so.absolute_tolerance = th.in_range("absolute_tolerance", 1e-6, 1e-14, 10.0, "K");
    so.max_order = static_cast<int>(th.integer("max_order", 5, 1, 5));
    so.max_steps = th.integer("max_steps", 1'000'000, 1, 2'000'000'000);
    so.krylov_dimension = static_cast<int>(th.integer("krylov_dimension", 20, 1, 500));
    so.explicit_safety = th.in_range("explicit_safety", 0.9, 0.01, 1.0, "fraction of the stability limit");
    so.setup_frequency = th.integer("setup_frequency", 20, 1, 100000);
    so.delta_gamma_max = th.in_range("delta_gamma_max", 0.3, 0.01, 10.0, "fraction");
    so.klu_ordering = static_cast<int>(th.integer("klu_ordering", 0, 0, 1));
    so.amg_gamma_tolerance = th.in_range("amg_gamma_tolerance", so.amg_gamma_tolerance, 0.0, 100.0,
                                         "relative change of gamma before the AMG hierarchy is rebuilt");
    so.amg_build_factor = th.in_range("amg_build_factor", so.amg_build_factor, 1.0, 1e6,
                                      "factor on gamma for the Newton matrix the AMG interpolations are built for");
    so.amg_aggressive_levels = static_cast<int>(th.integer("amg_aggressive_levels", 0, 0, 10));
    so.amg_min_stiffness = th.in_range("amg_min_stiffness", so.amg_min_stiffness, 0.0, 1e12,
                                       "gamma max |J_jj| below which AMG hands over to Jacobi");
    so.preconditioner = th.choice<HeatPreconditioner>(
        "preconditioner", HeatPreconditioner::Jacobi,
        {{"jacobi", HeatPreconditioner::Jacobi}, {"amg", HeatPreconditioner::Amg}, {"none", HeatPreconditioner::None}});
    sc.thermal.mean = th.choice<ConductivityMean>(
        "conductivity_mean", ConductivityMean::Harmonic,
        {{"harmonic", ConductivityMean::Harmonic}, {"arithmetic", ConductivityMean::Arithmetic}});
    sc.thermal.eta = th.in_range("eta", 0.1, 1e-4, 1.0, "fraction of h");
    sc.thermal.normalise = th.boolean("normalise", true);
    const bool preconditioner_set = th.has("preconditioner");
    th.finish();
    if (so.kind == HeatSolverKind::Auto && preconditioner_set)
      th.fail("preconditioner", "", "the automatic solver choice sets the preconditioner: name a thermal.solver too");
  }
  for (auto& r : root.tables("initial_temperature")) {
    TemperatureRegion reg;
    reg.center = r.vec("center", std::nullopt, "m", nv);
    if (sc.revolved && reg.center[0] != 0.0)
      r.fail("center", "[" + Reader::num(reg.center[0]) + ", " + Reader::num(reg.center[1]) + "]",
             "in a revolved (r, z) scene a circle off the axis would be a torus: centre it on the axis (r = 0), "
             "where it revolves to a sphere");
    reg.radius = r.positive("radius", std::nullopt, "m");
    reg.temperature = r.positive("temperature", std::nullopt, "K");
    r.finish();
    sc.temperature_regions.push_back(reg);
  }
  for (auto& r : root.tables("thermal_bc")) {
    ThermalBcSpec bc;
    bc.line = r.line();
    using K = ThermalBcSpec::Kind;
    bool implied_axis = false;  // an insulated wall on the axis of an (r, z) scene: added anyway
    bc.kind = r.choice<K>("kind", K::Dirichlet,
                          {{"dirichlet", K::Dirichlet},
                           {"insulated", K::Insulated},
                           {"convection", K::Convection},
                           {"flux", K::Flux},
                           {"fixed", K::Fixed}});
    if (bc.kind == K::Dirichlet || bc.kind == K::Insulated) {
      bc.point = r.vec("point", std::nullopt, "m", nv);
      bc.normal = r.vec("normal", std::nullopt, "unit vector into the material", nv);
      const double norm = std::hypot(bc.normal[0], bc.normal[1], bc.normal[2]);
      if (norm == 0.0) r.fail("normal", "", "expected a non-zero vector");
      if (rz) {
        // (r, z): a mirror plane is the axis (x = 0, material on x > 0), which is
        // insulated by symmetry, or a plane z = const; any other line revolves to a cone,
        // and mirror rings through a cone are not rings of the body.
        const bool on_axis = is_axis_plane(
            bc.point, std::array<double, 3>{bc.normal[0] / norm, bc.normal[1] / norm, bc.normal[2] / norm});
        if (on_axis && bc.kind == K::Dirichlet)
          r.fail("kind", "\"dirichlet\"", "the axis (x = 0) of an (r, z) scene is insulated by symmetry");
        if (!on_axis && !(bc.normal[0] == 0.0))
          r.fail("normal", "",
                 "an (r, z) scene's mirror walls are the axis (point [0, z], normal [1, 0]) or planes z = const "
                 "(normal [0, 1] or [0, -1]): any other line would revolve to a cone");
        implied_axis = on_axis;  // the reader adds the axis below (revolved: there is none)
        bc.point[0] = 0.0;       // revolved: the plane through (0, z, 0)
      }
    }
    if (bc.kind == K::Dirichlet || bc.kind == K::Fixed) bc.temperature = r.positive("temperature", std::nullopt, "K");
    if (bc.kind == K::Convection) {
      bc.h = r.positive("h", std::nullopt, "W/m^2/K");
      bc.t_inf = r.positive("t_inf", std::nullopt, "K");
    }
    if (bc.kind == K::Flux) bc.flux = r.number("flux", std::nullopt, "W/m^2, positive into the body");
    if (bc.kind == K::Convection || bc.kind == K::Flux || bc.kind == K::Fixed) {
      bc.has_box = r.has("min") || r.has("max") || bc.kind == K::Fixed;
      bc.box_min = r.vec("min", std::array<double, 3>{-1e30, -1e30, -1e30}, "m", nv);
      bc.box_max = r.vec("max", std::array<double, 3>{1e30, 1e30, 1e30}, "m", nv);
      if (nv == 2) bc.box_min[2] = -1e30, bc.box_max[2] = 1e30;
      // Revolved: a box bounds z (here y) only; bounds on r would need a ring region.
      if (sc.revolved) {
        if (bc.box_min[0] > 0.0 || bc.box_max[0] < 1e30)
          r.fail(bc.box_min[0] > 0.0 ? "min" : "max", "",
                 "in a revolved (r, z) scene a surface region may bound z only (give r from 0 or less to 1e30)");
        bc.box_min[0] = -1e30;
      }
    }
    r.finish();
    if (!implied_axis) sc.thermal_bcs.push_back(bc);
  }
  // An axisymmetric thermal scene's axis: an insulated mirror (T even in r).
  if (axisymmetric && sc.physics == Physics::Thermal) {
    ThermalBcSpec axis;
    axis.kind = ThermalBcSpec::Kind::Insulated;
    axis.normal = {1.0, 0.0, 0.0};
    sc.thermal_bcs.push_back(axis);
  }
  {  // The heat solver, now that the particle count and the conditions are known.
    auto& so = sc.thermal.solver;
    bool fixed = false;
    for (const auto& bc : sc.thermal_bcs) fixed |= bc.kind == ThermalBcSpec::Kind::Fixed;
    // Fixed-temperature particles: zero rows, non-zero columns, so no W makes W L
    // symmetric, and CG, Cholesky and the symmetric AMG cycle do not apply.
    if (fixed && needs_symmetric_weights(so))
      root.fail("thermal.solver", heat_solver_name(so),
                "needs a symmetric conduction operator, and a kind = \"fixed\" condition makes it unsymmetric: use "
                "\"cvode_spgmr\" (Jacobi) or \"cvode_klu\"");
    ResolvedHeatSolver resolved = resolve_heat_solver(
        so, {static_cast<long>(kept_particles), sc.dimension, sc.physics == Physics::ThermoMechanical, !fixed});
    so = resolved.options;
    sc.thermal.solver_reason = resolved.reason;
  }
  if (sc.physics == Physics::Mechanics && (!sc.thermal_bcs.empty() || !sc.temperature_regions.empty()))
    root.fail(
        sc.thermal_bcs.empty() ? "initial_temperature" : "thermal_bc", "",
        "thermal keys need scene.physics = \"thermal\" or \"thermomechanical\" (a mechanics scene is isothermal)");
  if (sc.physics == Physics::ThermoMechanical && sc.coupling.conduction == ConductionMode::Off &&
      !sc.thermal_bcs.empty())
    throw ConfigError("thermal_bc", "",
                      "not used with coupling.conduction = \"off\" (adiabatic: no surface exchange); remove it",
                      src.file, sc.thermal_bcs.front().line);
  if (sc.physics == Physics::ThermoMechanical)
    for (const auto& bc : sc.thermal_bcs)
      if (bc.kind != ThermalBcSpec::Kind::Convection && bc.kind != ThermalBcSpec::Kind::Flux)
        throw ConfigError("thermal_bc.kind", "",
                          "a thermomechanical scene takes convection and flux conditions on its free surface (the "
                          "rigid walls are insulated); mirror walls and fixed boxes are for thermal scenes",
                          src.file, bc.line);

  // Temperature-dependent k(T), c(T): both must stay positive over the temperatures
  // the scene starts from and holds its boundaries at (conduction stays within them;
  // a coupled run also checks as it heats).
  if (sc.physics != Physics::Mechanics) {
    double lo = 1e300, hi = -1e300;
    auto span = [&](double t) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    };
    for (const auto& b : sc.bodies) span(b.temperature);
    for (const auto& r : sc.temperature_regions) span(r.temperature);
    for (const auto& bc : sc.thermal_bcs) {
      if (bc.kind == ThermalBcSpec::Kind::Dirichlet || bc.kind == ThermalBcSpec::Kind::Fixed) span(bc.temperature);
      if (bc.kind == ThermalBcSpec::Kind::Convection) span(bc.t_inf);
    }
    for (std::size_t i = 0; i < sc.materials.size(); ++i) {
      const auto& d = sc.thermal_materials[i].dependence;
      for (double t : {lo, hi})
        if (!d.valid_at(t))
          mats[i].fail(d.specific_heat_factor(t) > 0.01 ? "conductivity_slope" : "specific_heat_slope", "",
                       "makes the property vanish at " + Reader::num(t) + " K, inside the scene's temperature range [" +
                           Reader::num(lo) + ", " + Reader::num(hi) + "] K");
    }
  }

  Reader out = root.table("output");
  sc.output.interval = out.non_negative("interval", 0.0, "s, 0 = end_time/20");
  sc.output.history_interval = out.non_negative("history_interval", 0.0, "s, 0 = every 10 steps");
  sc.output.vtk = out.boolean("vtk", true);
  // The revolved view of an (r, z) run for ParaView (io/vtk_output.hpp).
  sc.output.revolved_copies = static_cast<int>(out.integer("revolved_copies", 0, 0, 3600));
  if (sc.output.revolved_copies > 0 && sc.mechanics.geometry != Geometry::Axisymmetric)
    out.fail("revolved_copies", std::to_string(sc.output.revolved_copies),
             "not used: only an axisymmetric (r, z) scene has a revolved view (a 3D scene is 3D already)");
  if (sc.output.revolved_copies > 0 && !sc.output.vtk)
    out.fail("revolved_copies", std::to_string(sc.output.revolved_copies),
             "not used with output.vtk = false (the revolved view is a VTK series)");
  sc.output.checkpoint_interval =
      out.non_negative("checkpoint_interval", 0.0, "s of simulated time, 0 = only when a run stops early");
  out.finish();
  if (sc.output.checkpoint_interval > 0.0 && sc.end_time / sc.output.checkpoint_interval > 1e4)
    out.fail("checkpoint_interval", Reader::num(sc.output.checkpoint_interval),
             "gives more than 1e4 checkpoints over the run");
  // Output times must advance: at most 1e7 history rows and 1e5 snapshots per run
  // (so that t + interval > t in floating point, and the output stays readable).
  if (!(sc.end_time >= 1e-12)) scene.fail("end_time", Reader::num(sc.end_time), "expected end_time >= 1e-12 s");
  if (sc.output.history_interval > 0.0 && sc.end_time / sc.output.history_interval > 1e7)
    out.fail("history_interval", Reader::num(sc.output.history_interval),
             "gives more than 1e7 rows over end_time = " + Reader::num(sc.end_time) + " s; expected >= end_time/1e7");
  if (sc.output.interval > 0.0) {
    // Snapshots per phase at its own interval (phase.output_interval), else this one.
    double snapshots = 0.0, start = 0.0;
    if (sc.coupling.phases.empty()) snapshots = sc.end_time / sc.output.interval;
    for (const auto& ph : sc.coupling.phases) {
      if (!(ph.output_interval > 0.0)) snapshots += (ph.end_time - start) / sc.output.interval;
      start = ph.end_time;
    }
    if (snapshots > 1e5)
      out.fail("interval", Reader::num(sc.output.interval),
               "gives more than 1e5 snapshots over the run (" + Reader::num(snapshots) + ")");
  }
  // 0 with [[phase]] blocks: each phase takes 1/20 of its own length (runner).
  if (sc.output.interval == 0.0 && !root.has("phase")) sc.output.interval = sc.end_time / 20.0;

  root.finish();
  return sc;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  Source src{name, {}};
  toml::table doc;
  try {
    doc = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw ConfigError("(syntax)", "", std::string(e.description()), name, static_cast<int>(e.source().begin.line));
  }
  for (const auto& o : overrides) apply_override(doc, o, src);
  return read_scene(doc, src);
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  // A scene is a regular file of reasonable size (not a FIFO, a device or a folder).
  {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::is_regular_file(status))
      throw ConfigError("(file)", path, "expected a regular file (not a folder, device or pipe)", path, 0);
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size > 16u * 1024u * 1024u)
      throw ConfigError("(file)", path, "expected a scene file of at most 16 MB", path, 0);
  }
  std::ifstream in(path);
  if (!in) throw ConfigError("(file)", path, "cannot open the scene file", path, 0);
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_scene(buf.str(), path, overrides);
}

}  // namespace thermosph
