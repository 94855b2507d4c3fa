#include "shared/config/cli.hpp"
#include "shared/config/parameters.hpp"
#include "shared/util/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

enum class Scheme { central_difference, leapfrog };

// Stands in for Eigen::Vector3d (this test does not link Eigen): vec3 binds
// any member with v[0..2].
struct Point {
  double xyz[3] = {0, 0, 0};
  Point() = default;
  Point(double x, double y, double z) : xyz{x, y, z} {}
  double& operator[](int i) { return xyz[i]; }
  double operator[](int i) const { return xyz[i]; }
  double x() const { return xyz[0]; }
  double y() const { return xyz[1]; }
  double z() const { return xyz[2]; }
  bool operator==(const Point&) const = default;
};

struct TimeSection {
  double end_time = 0;
  double safety = 0;
  std::string integrator;
  std::int64_t max_steps = 0;
  bool report = false;
  static void declare(fdem::Section<TimeSection>& s) {
    s.real("end_time", &TimeSection::end_time, 1e-3, fdem::Range::positive(), "simulated time [s]");
    s.real("safety", &TimeSection::safety, 0.8, fdem::Range::left_open(0, 1),
           "dt = safety * min(dt_FE, dt_DE)");
    s.choice("integrator", &TimeSection::integrator, "central_difference",
             {"central_difference", "leapfrog"}, "time integration scheme");
    s.integer("max_steps", &TimeSection::max_steps, 1000, fdem::Range::at_least(1),
              "stop after this many steps");
    s.boolean("report", &TimeSection::report, false, "print a step report");
  }
};

struct MeshSection {
  std::string file;
  Point origin;
  std::vector<double> refine;
  int level = 0;
  Scheme scheme = Scheme::central_difference;
  static void declare(fdem::Section<MeshSection>& s) {
    s.string("file", &MeshSection::file, fdem::required, "mesh file (.msh)");
    s.vec3("origin", &MeshSection::origin, {0, 0, 0}, fdem::Range::any(), "mesh offset [m]");
    s.reals("refine", &MeshSection::refine, {}, fdem::Range::right_open(0, 1),
            "refinement fractions");
    s.integer("level", &MeshSection::level, 0, fdem::Range::closed(0, 8), "refinement level");
    s.choice("scheme", &MeshSection::scheme, Scheme::central_difference,
             {{"central_difference", Scheme::central_difference}, {"leapfrog", Scheme::leapfrog}},
             "an enum choice");
  }
};

struct Compression {
  int level = 0;
  bool shuffle = false;
  static void declare(fdem::Section<Compression>& s) {
    s.integer("level", &Compression::level, 4, fdem::Range::closed(0, 9), "gzip level");
    s.boolean("shuffle", &Compression::shuffle, true, "HDF5 shuffle filter");
  }
};

struct OutputSection {
  std::string dir;
  double every = 0;
  std::vector<std::string> fields;
  Compression compression;
  static void declare(fdem::Section<OutputSection>& s) {
    s.string("dir", &OutputSection::dir, "out", "output folder");
    s.real("every", &OutputSection::every, 1e-5, fdem::Range::positive(), "frame interval [s]");
    s.strings("fields", &OutputSection::fields, {"displacement"}, "fields written per frame");
    s.section("compression", &OutputSection::compression, "HDF5 compression");
  }
};

struct BoundaryCondition {
  std::string name, group, type;
  std::array<double, 3> value{};
  static void declare(fdem::Section<BoundaryCondition>& s) {
    s.string("name", &BoundaryCondition::name, fdem::required, "label in the results");
    s.string("group", &BoundaryCondition::group, fdem::required, "node group");
    s.choice("type", &BoundaryCondition::type, "fixed", {"fixed", "velocity", "force"},
             "what is imposed");
    s.vec3("value", &BoundaryCondition::value, {0, 0, 0}, fdem::Range::any(), "imposed vector");
  }
};

struct Case {
  std::string title;
  TimeSection time;
  MeshSection mesh;
  OutputSection output;
  std::vector<BoundaryCondition> bcs;
  static void declare(fdem::Section<Case>& s) {
    s.string("title", &Case::title, "untitled", "free text");
    s.section("time", &Case::time, "time integration");
    s.section("mesh", &Case::mesh, fdem::required, "the FE mesh");
    s.section("output", &Case::output, "results");
    s.list("boundary_conditions", &Case::bcs, "constraints on node groups");
  }
};

// One file per test: ctest may run tests in parallel.
std::filesystem::path case_path() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::filesystem::path(FDEM_TEST_TMP) /
         (std::string("config_") + info->test_suite_name() + "_" + info->name() + ".yaml");
}

std::filesystem::path write_case(const std::string& text) {
  std::filesystem::create_directories(FDEM_TEST_TMP);
  const auto path = case_path();
  std::ofstream(path) << text;
  return path;
}

template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const fdem::InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

// Parses `text` written to a file; returns the error message.
std::string case_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  const auto path = write_case(text);
  return input_error([&] { fdem::parse_case_file<Case>(path, overrides); });
}

// Prefix every expected message with the file name the test wrote.
std::string at(const std::string& where_and_what) {
  return case_path().string() + ":" + where_and_what;
}

const std::string minimal = "mesh:\n  file: bar.msh\n";

} // namespace

TEST(Range, EndsOpenOrClosed) {
  EXPECT_FALSE(fdem::Range::positive().contains(0));
  EXPECT_TRUE(fdem::Range::positive().contains(1e-300));
  EXPECT_FALSE(fdem::Range::positive().contains(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(fdem::Range::non_negative().contains(0));
  EXPECT_TRUE(fdem::Range::closed(0, 1).contains(0));
  EXPECT_TRUE(fdem::Range::closed(0, 1).contains(1));
  EXPECT_FALSE(fdem::Range::open(0, 1).contains(0));
  EXPECT_FALSE(fdem::Range::open(0, 1).contains(1));
  EXPECT_FALSE(fdem::Range::left_open(0, 1).contains(0));
  EXPECT_TRUE(fdem::Range::left_open(0, 1).contains(1));
  EXPECT_TRUE(fdem::Range::right_open(0, 1).contains(0));
  EXPECT_FALSE(fdem::Range::right_open(0, 1).contains(1));
  EXPECT_FALSE(fdem::Range::any().contains(std::nan("")));
  EXPECT_EQ(fdem::Range::positive().str(), "(0, inf)");
  EXPECT_EQ(fdem::Range::closed(0, 1).str(), "[0, 1]");
  EXPECT_EQ(fdem::Range::at_most(2.5).str(), "(-inf, 2.5]");
  EXPECT_EQ(fdem::Range::right_open(-1, 1e-3).str(), "[-1, 0.001)");
}

TEST(CaseFile, DefaultsFilled) {
  const Case c = fdem::parse_case_file<Case>(write_case(minimal));
  EXPECT_EQ(c.title, "untitled");
  EXPECT_EQ(c.time.end_time, 1e-3);
  EXPECT_EQ(c.time.safety, 0.8);
  EXPECT_EQ(c.time.integrator, "central_difference");
  EXPECT_EQ(c.time.max_steps, 1000);
  EXPECT_FALSE(c.time.report);
  EXPECT_EQ(c.mesh.file, "bar.msh");
  EXPECT_EQ(c.mesh.origin, Point());
  EXPECT_TRUE(c.mesh.refine.empty());
  EXPECT_EQ(c.mesh.scheme, Scheme::central_difference);
  EXPECT_EQ(c.output.dir, "out");
  EXPECT_EQ(c.output.fields, std::vector<std::string>{"displacement"});
  EXPECT_EQ(c.output.compression.level, 4);
  EXPECT_TRUE(c.output.compression.shuffle);
  EXPECT_TRUE(c.bcs.empty());

  const Case d = fdem::defaults<Case>();
  EXPECT_EQ(d.time.safety, 0.8);
  EXPECT_EQ(d.output.compression.level, 4);
  EXPECT_TRUE(d.mesh.file.empty()); // required: no default
}

TEST(CaseFile, ValuesOfEveryKind) {
  const Case c = fdem::parse_case_file<Case>(write_case(R"(title: "notched plate"
time:
  end_time: 2.5e-4
  safety: 1
  integrator: leapfrog
  max_steps: +20
  report: Yes
mesh:
  file: plate.msh
  origin: [1, -2.5, -1e308]
  refine: [0, 0.5]
  level: 8
  scheme: leapfrog
output:
  fields: [displacement, strain]
  compression: {level: 0, shuffle: off}
)"));
  EXPECT_EQ(c.title, "notched plate");
  EXPECT_EQ(c.time.end_time, 2.5e-4);
  EXPECT_EQ(c.time.safety, 1.0); // (0, 1]: the closed end is allowed
  EXPECT_EQ(c.time.integrator, "leapfrog");
  EXPECT_EQ(c.time.max_steps, 20);
  EXPECT_TRUE(c.time.report);
  EXPECT_EQ(c.mesh.origin.x(), 1);
  EXPECT_EQ(c.mesh.origin.y(), -2.5);
  EXPECT_EQ(c.mesh.origin.z(), -1e308);
  EXPECT_EQ(c.mesh.refine, (std::vector<double>{0, 0.5}));
  EXPECT_EQ(c.mesh.level, 8);
  EXPECT_EQ(c.mesh.scheme, Scheme::leapfrog);
  EXPECT_EQ(c.output.fields, (std::vector<std::string>{"displacement", "strain"}));
  EXPECT_EQ(c.output.compression.level, 0);
  EXPECT_FALSE(c.output.compression.shuffle);
}

TEST(CaseFile, UnknownKeyWithLineAndColumn) {
  EXPECT_EQ(case_error(minimal + "time:\n  safety: 0.5\n  end_tme: 1\n"),
            at("5:3: unknown key 'end_tme' in section 'time' (allowed: end_time, safety, "
               "integrator, max_steps, report)"));
  EXPECT_EQ(case_error(minimal + "tiem:\n  end_time: 1\n"),
            at("3:1: unknown top-level key 'tiem' (allowed: title, time, mesh, output, "
               "boundary_conditions)"));
  EXPECT_EQ(case_error(minimal + "output:\n  compression:\n    levle: 3\n"),
            at("5:5: unknown key 'levle' in section 'output.compression' (allowed: level, "
               "shuffle)"));
}

TEST(CaseFile, WrongTypeWithLineAndColumn) {
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: abc\n"),
            at("4:13: time.end_time: expected a real number, got 'abc'"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: nan\n"),
            at("4:13: time.end_time: expected a real number, got 'nan'"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: 1e-3s\n"),
            at("4:13: time.end_time: expected a real number, got '1e-3s'"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: [1]\n"),
            at("4:13: time.end_time: expected a real number, got a list"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time:\n"),
            at("4:3: time.end_time: expected a real number, got no value"));
  EXPECT_EQ(case_error(minimal + "time:\n  max_steps: 1.5\n"),
            at("4:14: time.max_steps: expected an integer, got '1.5'"));
  EXPECT_EQ(case_error(minimal + "time:\n  max_steps: 1e6\n"),
            at("4:14: time.max_steps: expected an integer, got '1e6'"));
  EXPECT_EQ(case_error(minimal + "time:\n  report: maybe\n"),
            at("4:11: time.report: expected true or false, got 'maybe'"));
  EXPECT_EQ(case_error(minimal + "time:\n  integrator: rk4\n"),
            at("4:15: time.integrator: expected one of (central_difference, leapfrog), got "
               "'rk4'"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  scheme: euler\n"),
            at("3:11: mesh.scheme: expected one of (central_difference, leapfrog), got 'euler'"));
  EXPECT_EQ(case_error("title: {a: 1}\n" + minimal),
            at("1:8: title: expected a string, got a mapping"));
}

TEST(CaseFile, OutOfRangeBothEnds) {
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: -1\n"),
            at("4:13: time.end_time = -1 is out of range (0, inf)"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: 0\n"),
            at("4:13: time.end_time = 0 is out of range (0, inf)"));
  EXPECT_EQ(case_error(minimal + "time:\n  end_time: .inf\n"),
            at("4:13: time.end_time = .inf is out of range (0, inf)"));
  EXPECT_EQ(case_error(minimal + "time:\n  safety: 0\n"),
            at("4:11: time.safety = 0 is out of range (0, 1]"));
  EXPECT_EQ(case_error(minimal + "time:\n  safety: 1.0000001\n"),
            at("4:11: time.safety = 1.0000001 is out of range (0, 1]"));
  EXPECT_EQ(case_error(minimal + "time:\n  max_steps: 0\n"),
            at("4:14: time.max_steps = 0 is out of range [1, inf)"));
  EXPECT_EQ(case_error(minimal + "time:\n  max_steps: 99999999999999999999\n"),
            at("4:14: time.max_steps = 99999999999999999999 is out of range [1, inf)"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  level: 9\n"),
            at("3:10: mesh.level = 9 is out of range [0, 8]"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  level: -1\n"),
            at("3:10: mesh.level = -1 is out of range [0, 8]"));
  // Each element of a list is checked, and named by its position.
  EXPECT_EQ(case_error("mesh:\n  file: a\n  refine: [0.5, 1]\n"),
            at("3:17: mesh.refine[1] = 1 is out of range [0, 1)"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  origin: [0, x, 0]\n"),
            at("3:15: mesh.origin[1]: expected a real number, got 'x'"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  origin: [0, 0]\n"),
            at("3:11: mesh.origin: expected a list of 3 real numbers, got a list of 2"));
  EXPECT_EQ(case_error("mesh:\n  file: a\n  origin: 0\n"),
            at("3:11: mesh.origin: expected a list of 3 real numbers, got '0'"));
}

TEST(CaseFile, MissingRequired) {
  // A required key: the line of its section.
  EXPECT_EQ(case_error("time:\n  safety: 0.5\nmesh:\n  level: 2\n"),
            at("3:1: missing required key 'file' in section 'mesh'"));
  // A required section: the file.
  EXPECT_EQ(case_error("time:\n  safety: 0.5\n"),
            case_path().string() + ": missing required section 'mesh'");
  EXPECT_EQ(case_error(""), case_path().string() + ": missing required section 'mesh'");
  EXPECT_EQ(case_error("# only a comment\n"),
            case_path().string() + ": missing required section 'mesh'");
  // Present but empty: its required keys are missing.
  EXPECT_EQ(case_error("mesh:\n"), at("1:1: missing required key 'file' in section 'mesh'"));
}

TEST(CaseFile, NotAMapping) {
  EXPECT_EQ(case_error(minimal + "time: 3\n"),
            at("3:7: section 'time' must be a mapping of key: value, got '3'"));
  EXPECT_EQ(case_error(minimal + "time:\n  - end_time\n"),
            at("4:3: section 'time' must be a mapping of key: value, got a list"));
  EXPECT_EQ(case_error("- a\n- b\n"),
            at("1:1: expected a mapping of sections (key: value) at top level, got a list"));
  EXPECT_EQ(case_error("just text\n"),
            at("1:1: expected a mapping of sections (key: value) at top level, got 'just text'"));
}

TEST(CaseFile, YamlSyntaxErrorHasLine) {
  const std::string e = case_error(minimal + "time:\n  end_time: [1, 2\n  safety: 3\n");
  EXPECT_EQ(e.rfind(at("5:"), 0), 0u) << e;
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;

  const std::string tab = case_error("mesh:\n  file: a\n bad: 1\n");
  EXPECT_EQ(tab.rfind(at("3:"), 0), 0u) << tab;
  EXPECT_NE(tab.find("YAML syntax error"), std::string::npos) << tab;
}

TEST(CaseFile, DuplicateKeys) {
  EXPECT_EQ(case_error(minimal + "time:\n  safety: 0.5\n  safety: 0.6\n"),
            at("5:3: duplicate key 'safety' in section 'time' (first at line 4)"));
  EXPECT_EQ(case_error(minimal + "mesh:\n  file: b\n"),
            at("3:1: duplicate key 'mesh' at top level (first at line 1)"));
}

TEST(CaseFile, MissingFile) {
  const auto path = std::filesystem::path(FDEM_TEST_TMP) / "config_no_such_file.yaml";
  EXPECT_EQ(input_error([&] { fdem::parse_case_file<Case>(path); }),
            path.string() + ": no such file (the case file)");
}

TEST(CaseFile, ListsOfSections) {
  const std::string text = minimal + R"(boundary_conditions:
  - name: bottom
    group: z0
  - {name: top, group: z1, type: velocity, value: [0, 0, -1.5]}
)";
  const Case c = fdem::parse_case_file<Case>(write_case(text));
  ASSERT_EQ(c.bcs.size(), 2u);
  EXPECT_EQ(c.bcs[0].name, "bottom");
  EXPECT_EQ(c.bcs[0].type, "fixed"); // default filled inside a list entry
  EXPECT_EQ(c.bcs[0].value, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(c.bcs[1].type, "velocity");
  EXPECT_EQ(c.bcs[1].value, (std::array<double, 3>{0, 0, -1.5}));

  EXPECT_EQ(case_error(minimal + "boundary_conditions:\n  - name: a\n    group: g\n    "
                                 "type: glue\n"),
            at("6:11: boundary_conditions.0.type: expected one of (fixed, velocity, force), got "
               "'glue'"));
  EXPECT_EQ(case_error(minimal + "boundary_conditions:\n  - name: a\n    group: g\n  - name: "
                                 "b\n    valeu: [1, 2, 3]\n"),
            at("7:5: unknown key 'valeu' in section 'boundary_conditions.1' (allowed: name, "
               "group, type, value)"));
  EXPECT_EQ(case_error(minimal + "boundary_conditions:\n  - name: a\n"),
            at("4:5: missing required key 'group' in section 'boundary_conditions.0'"));
  EXPECT_EQ(case_error(minimal + "boundary_conditions:\n  - fixed\n"),
            at("4:5: boundary_conditions.0: expected a mapping of key: value, got 'fixed'"));
  EXPECT_EQ(case_error(minimal + "boundary_conditions: {name: a}\n"),
            at("3:22: boundary_conditions: expected a list of entries (- key: value), got a "
               "mapping"));
  // An empty value is an empty list.
  EXPECT_TRUE(
      fdem::parse_case_file<Case>(write_case(minimal + "boundary_conditions:\n")).bcs.empty());
}

namespace {
struct Material {
  std::string name;
  double E = 0;
  static void declare(fdem::Section<Material>& s) {
    s.string("name", &Material::name, fdem::required, "");
    s.real("E", &Material::E, fdem::required, fdem::Range::positive(), "Young's modulus [Pa]");
  }
};
struct NeedsMaterials {
  std::vector<Material> materials;
  static void declare(fdem::Section<NeedsMaterials>& s) {
    s.list("materials", &NeedsMaterials::materials, fdem::required, "at least one material");
  }
};
} // namespace

TEST(CaseFile, RequiredListNeedsAnEntry) {
  EXPECT_EQ(input_error([] { fdem::parse_case_text<NeedsMaterials>("{}", "m.yaml"); }),
            "m.yaml: missing required list 'materials'");
  EXPECT_EQ(input_error([] { fdem::parse_case_text<NeedsMaterials>("materials: []", "m.yaml"); }),
            "m.yaml:1:12: materials: needs at least 1 entry");
  const auto m =
      fdem::parse_case_text<NeedsMaterials>("materials:\n  - {name: steel, E: 2.1e11}\n", "m.yaml");
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].E, 2.1e11);
}

TEST(Overrides, ChangeValuesBeforeValidation) {
  const std::string text = minimal + R"(time:
  end_time: 1
boundary_conditions:
  - {name: bottom, group: z0}
  - {name: top, group: z1, type: velocity}
)";
  const Case c = fdem::parse_case_file<Case>(
      write_case(text), {"time.end_time=2e-3", "boundary_conditions.1.value=[0, 0, -2]",
                         "boundary_conditions.bottom.type=force", "output.compression.level=9",
                         "title='a: b'", "time.end_time=3e-3"});
  EXPECT_EQ(c.time.end_time, 3e-3); // the last override of a key wins
  EXPECT_EQ(c.bcs[1].value, (std::array<double, 3>{0, 0, -2}));
  EXPECT_EQ(c.bcs[0].type, "force");
  EXPECT_EQ(c.output.compression.level, 9); // sections created on the way
  EXPECT_EQ(c.title, "a: b");
  // A required key can come from an override alone.
  const Case d = fdem::parse_case_file<Case>(write_case("mesh: {}\n"), {"mesh.file=x.msh"});
  EXPECT_EQ(d.mesh.file, "x.msh");
}

TEST(Overrides, ErrorsNameTheOverride) {
  const std::string text = minimal + "boundary_conditions:\n  - {name: top, group: z1}\n";
  EXPECT_EQ(case_error(text, {"time.end_time=-1"}),
            "--set time.end_time=-1: time.end_time = -1 is out of range (0, inf)");
  EXPECT_EQ(case_error(text, {"time.end_time=abc"}),
            "--set time.end_time=abc: time.end_time: expected a real number, got 'abc'");
  EXPECT_EQ(case_error(text, {"time.end_tme=1"}),
            "--set time.end_tme=1: unknown key 'end_tme' in section 'time' (allowed: end_time, "
            "safety, integrator, max_steps, report)");
  EXPECT_EQ(case_error(text, {"tme.end_time=1"}),
            "--set tme.end_time=1: unknown top-level key 'tme' (allowed: title, time, mesh, "
            "output, boundary_conditions)");
  EXPECT_EQ(case_error(text, {"boundary_conditions.top.type=glue"}),
            "--set boundary_conditions.top.type=glue: boundary_conditions.0.type: expected one of "
            "(fixed, velocity, force), got 'glue'");
  EXPECT_EQ(case_error(text, {"boundary_conditions.3.type=fixed"}),
            "--set boundary_conditions.3.type=fixed: 'boundary_conditions' has no entry '3' (it "
            "has 1 entries; use an index from 0 or an entry's name)");
  EXPECT_EQ(case_error("title: t\n" + text, {"title.x=1"}),
            "--set title.x=1: 'title' is a value, not a section");
  // A value that is YAML of the wrong shape is reported like one in the file.
  EXPECT_EQ(case_error(text, {"title=a: b"}),
            "--set title=a: b: title: expected a string, got a mapping");
  EXPECT_EQ(case_error(text, {"time.end_time"}),
            "--set time.end_time: expected section.key=value, e.g. --set time.end_time=2e-3");
  EXPECT_EQ(case_error(text, {"time..end_time=1"}),
            "--set time..end_time=1: empty key in 'time..end_time'");
  const std::string bad_yaml = case_error(text, {"mesh.origin=[1, 2"});
  EXPECT_EQ(bad_yaml.rfind("--set mesh.origin=[1, 2: the value is not valid YAML", 0), 0u)
      << bad_yaml;
  // Errors elsewhere still point into the file.
  EXPECT_EQ(case_error(minimal + "time:\n  safety: 2\n", {"time.end_time=1"}),
            at("4:11: time.safety = 2 is out of range (0, 1]"));
}

TEST(ResolvedConfig, RoundTrip) {
  const std::string text = R"(title: "yes"
time: {end_time: 0.1, safety: 0.30000000000000004, max_steps: 7, report: true}
mesh: {file: "a b: c.msh", origin: [1e-300, -0, 123456789.125], refine: [0.1, 0.2], level: 3,
       scheme: leapfrog}
output: {dir: "", fields: ["123", "# not a comment", "x,y"], compression: {level: 1}}
boundary_conditions:
  - {name: "null", group: "true", value: [1, 2, 3]}
)";
  const Case a = fdem::parse_case_text<Case>(text, "a.yaml");
  const std::string dumped = fdem::to_yaml(a);
  const Case b = fdem::parse_case_text<Case>(dumped, "dumped.yaml");
  EXPECT_EQ(fdem::to_yaml(b), dumped);
  EXPECT_EQ(b.title, "yes");
  EXPECT_EQ(b.time.end_time, 0.1);
  EXPECT_EQ(b.time.safety, 0.30000000000000004);
  EXPECT_EQ(b.time.max_steps, 7);
  EXPECT_TRUE(b.time.report);
  EXPECT_EQ(b.mesh.file, "a b: c.msh");
  EXPECT_EQ(b.mesh.origin, a.mesh.origin);
  EXPECT_EQ(b.mesh.origin.x(), 1e-300);
  EXPECT_EQ(b.mesh.refine, a.mesh.refine);
  EXPECT_EQ(b.mesh.scheme, Scheme::leapfrog);
  EXPECT_EQ(b.output.dir, "");
  EXPECT_EQ(b.output.fields, a.output.fields);
  EXPECT_EQ(b.output.compression.level, 1);
  ASSERT_EQ(b.bcs.size(), 1u);
  EXPECT_EQ(b.bcs[0].name, "null");
  EXPECT_EQ(b.bcs[0].group, "true");
  // Every key is written, defaults included, in declaration order.
  for (const char* key : {"title:", "end_time:", "integrator: central_difference", "level: 3",
                          "shuffle: true", "every: 1e-05", "boundary_conditions:", "type: fixed"})
    EXPECT_NE(dumped.find(key), std::string::npos) << key << "\n" << dumped;
  EXPECT_LT(dumped.find("title:"), dumped.find("time:"));
  EXPECT_LT(dumped.find("time:"), dumped.find("mesh:"));
  // Strings a generic YAML reader would take for numbers or booleans are quoted.
  EXPECT_NE(dumped.find("title: \"yes\""), std::string::npos) << dumped;

  // An empty list and a default-only case round-trip too.
  const Case m = fdem::parse_case_text<Case>(minimal, "m.yaml");
  const std::string md = fdem::to_yaml(m);
  EXPECT_NE(md.find("boundary_conditions: []"), std::string::npos) << md;
  EXPECT_EQ(fdem::to_yaml(fdem::parse_case_text<Case>(md, "md.yaml")), md);
}

TEST(ResolvedConfig, EchoLines) {
  const Case c = fdem::parse_case_text<Case>(
      minimal + "boundary_conditions:\n  - {name: top, group: z1, value: [0, 0, 1]}\n", "e.yaml");
  const auto lines = fdem::echo_lines(c);
  auto has = [&](const std::string& l) {
    return std::find(lines.begin(), lines.end(), l) != lines.end();
  };
  EXPECT_TRUE(has("title = untitled"));
  EXPECT_TRUE(has("time.end_time = 0.001"));
  EXPECT_TRUE(has("time.report = false"));
  EXPECT_TRUE(has("mesh.origin = [0, 0, 0]"));
  EXPECT_TRUE(has("mesh.scheme = central_difference"));
  EXPECT_TRUE(has("output.fields = [displacement]"));
  EXPECT_TRUE(has("output.compression.level = 4"));
  EXPECT_TRUE(has("boundary_conditions.0.name = top"));
  EXPECT_TRUE(has("boundary_conditions.0.value = [0, 0, 1]"));
  // One line per scalar key: 1 + 5 + 5 + 3 + 2 + 4.
  EXPECT_EQ(lines.size(), 20u);
}

TEST(ResolvedConfig, ReferenceMarkdownListsEveryKey) {
  const std::string md = fdem::reference_markdown<Case>("Case file reference");
  EXPECT_EQ(md.rfind("# Case file reference", 0), 0u);
  for (const char* heading : {"## Top level", "## `time`", "## `mesh`", "## `output`",
                              "## `output.compression`", "## `boundary_conditions[]` (each entry)"})
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  for (const char* row :
       {"| `end_time` | real | `0.001` | (0, inf) | simulated time [s] |",
        "| `safety` | real | `0.8` | (0, 1] |",
        "| `integrator` | choice | `central_difference` | `central_difference`, `leapfrog` |",
        "| `max_steps` | integer | `1000` | [1, inf) |", "| `file` | string | **required** |",
        "| `origin` | 3 reals | `[0, 0, 0]` | each any |", "| `level` | integer | `0` | [0, 8] |",
        "| `mesh` | section | **required** |", "| `dir` | string | `out` |",
        "| `boundary_conditions` | list of sections | `[]` |"})
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
}

namespace {
struct BadDefault {
  double x = 0;
  static void declare(fdem::Section<BadDefault>& s) {
    s.real("x", &BadDefault::x, -1, fdem::Range::positive(), "");
  }
};
struct TwiceDeclared {
  double x = 0, y = 0;
  static void declare(fdem::Section<TwiceDeclared>& s) {
    s.real("x", &TwiceDeclared::x, 1, fdem::Range::any(), "");
    s.real("x", &TwiceDeclared::y, 1, fdem::Range::any(), "");
  }
};
struct BadChoice {
  std::string c;
  static void declare(fdem::Section<BadChoice>& s) { s.choice("c", &BadChoice::c, "z", {"a"}, ""); }
};
} // namespace

TEST(Declaration, ProgrammingMistakesThrowLogicError) {
  EXPECT_THROW(fdem::defaults<BadDefault>(), std::logic_error);
  EXPECT_THROW(fdem::defaults<TwiceDeclared>(), std::logic_error);
  EXPECT_THROW(fdem::defaults<BadChoice>(), std::logic_error);
}

TEST(Declaration, InfinityOnlyWhereTheRangeIncludesIt) {
  struct Limits {
    double cap = 0;
    static void declare(fdem::Section<Limits>& s) {
      s.real("cap", &Limits::cap, 1,
             fdem::Range::closed(0, std::numeric_limits<double>::infinity()), "");
    }
  };
  EXPECT_TRUE(std::isinf(fdem::parse_case_text<Limits>("cap: .inf", "l.yaml").cap));
  EXPECT_TRUE(std::isinf(fdem::parse_case_text<Limits>("cap: +inf", "l.yaml").cap));
  EXPECT_EQ(input_error([] { fdem::parse_case_text<Limits>("cap: -.inf", "l.yaml"); }),
            "l.yaml:1:6: cap = -.inf is out of range [0, inf]");
  const auto round = fdem::parse_case_text<Limits>("cap: .inf", "l.yaml");
  EXPECT_EQ(fdem::to_yaml(round), "cap: .inf\n");
}

TEST(Declaration, NarrowIntegersKeepTheirTypeRange) {
  struct Narrow {
    std::uint8_t u = 0;
    static void declare(fdem::Section<Narrow>& s) {
      s.integer("u", &Narrow::u, 1, fdem::Range::any(), "");
    }
  };
  EXPECT_EQ(fdem::parse_case_text<Narrow>("u: 255", "n.yaml").u, 255);
  EXPECT_EQ(input_error([] { fdem::parse_case_text<Narrow>("u: 256", "n.yaml"); }),
            "n.yaml:1:4: u = 256 is out of range [0, 255]");
}

// ------------------------------------------- defaults from the members ----

namespace {

// Every kind declared without a default: each key's default is the member's initial value.
struct Initialised {
  double r = 2.5;
  std::int64_t n = 7;
  int small = -3;
  bool flag = true;
  std::string text = "abc";
  std::string pick = "two";
  Scheme scheme = Scheme::leapfrog;
  Point where{1, -2, 0.5};
  std::vector<double> xs{0.25, 4};
  std::vector<std::string> names{"x", "z"};
  std::string needed;
  static void declare(fdem::Section<Initialised>& s) {
    using I = Initialised;
    s.real("r", &I::r, fdem::Range::positive(), "a real");
    s.integer("n", &I::n, fdem::Range::at_least(0), "an integer");
    s.integer("small", &I::small, fdem::Range::closed(-10, 10), "a narrow integer");
    s.boolean("flag", &I::flag, "a flag");
    s.string("text", &I::text, "a string");
    s.choice("pick", &I::pick, {"one", "two", "three"}, "a choice");
    s.choice("scheme", &I::scheme,
             {{"central_difference", Scheme::central_difference}, {"leapfrog", Scheme::leapfrog}},
             "an enum choice");
    s.vec3("where", &I::where, fdem::Range::any(), "three reals");
    s.reals("xs", &I::xs, fdem::Range::non_negative(), "reals");
    s.strings("names", &I::names, "strings");
    s.string("needed", &I::needed, fdem::required, "still required");
  }
};

// The same keys with the same defaults written out in the declaration.
struct Explicit {
  double r = 0;
  std::int64_t n = 0;
  int small = 0;
  bool flag = false;
  std::string text, pick;
  Scheme scheme = Scheme::central_difference;
  Point where;
  std::vector<double> xs;
  std::vector<std::string> names;
  std::string needed;
  static void declare(fdem::Section<Explicit>& s) {
    using E = Explicit;
    s.real("r", &E::r, 2.5, fdem::Range::positive(), "a real");
    s.integer("n", &E::n, 7, fdem::Range::at_least(0), "an integer");
    s.integer("small", &E::small, -3, fdem::Range::closed(-10, 10), "a narrow integer");
    s.boolean("flag", &E::flag, true, "a flag");
    s.string("text", &E::text, "abc", "a string");
    s.choice("pick", &E::pick, "two", {"one", "two", "three"}, "a choice");
    s.choice("scheme", &E::scheme, Scheme::leapfrog,
             {{"central_difference", Scheme::central_difference}, {"leapfrog", Scheme::leapfrog}},
             "an enum choice");
    s.vec3("where", &E::where, {1, -2, 0.5}, fdem::Range::any(), "three reals");
    s.reals("xs", &E::xs, {0.25, 4}, fdem::Range::non_negative(), "reals");
    s.strings("names", &E::names, {"x", "z"}, "strings");
    s.string("needed", &E::needed, fdem::required, "still required");
  }
};

struct InitialisedOutOfRange {
  double x = -1;
  static void declare(fdem::Section<InitialisedOutOfRange>& s) {
    s.real("x", &InitialisedOutOfRange::x, fdem::Range::positive(), "");
  }
};
struct InitialisedNotAChoice {
  std::string c; // "" is not one of the choices
  static void declare(fdem::Section<InitialisedNotAChoice>& s) {
    s.choice("c", &InitialisedNotAChoice::c, {"a", "b"}, "");
  }
};
struct InitialisedEnumWithoutName {
  Scheme scheme = Scheme::leapfrog;
  static void declare(fdem::Section<InitialisedEnumWithoutName>& s) {
    s.choice("scheme", &InitialisedEnumWithoutName::scheme,
             {{"central_difference", Scheme::central_difference}}, "");
  }
};
struct InitialisedOutOfElementRange {
  std::vector<double> xs{1, -1};
  static void declare(fdem::Section<InitialisedOutOfElementRange>& s) {
    s.reals("xs", &InitialisedOutOfElementRange::xs, fdem::Range::non_negative(), "");
  }
};

} // namespace

TEST(DefaultFromMember, EveryKindTakesTheMembersInitialValue) {
  const fdem::SectionSpec& spec = *fdem::spec_of<Initialised>();
  const auto def = [&](const char* name) {
    const fdem::Key* k = spec.find(name);
    EXPECT_NE(k, nullptr) << name;
    EXPECT_FALSE(k->required) << name;
    EXPECT_TRUE(k->default_value.has_value()) << name;
    return k->default_value.value_or(fdem::Value());
  };
  EXPECT_EQ(def("r"), fdem::Value(2.5));
  EXPECT_EQ(def("n"), fdem::Value(std::int64_t{7}));
  EXPECT_EQ(def("small"), fdem::Value(std::int64_t{-3}));
  EXPECT_EQ(def("flag"), fdem::Value(true));
  EXPECT_EQ(def("text"), fdem::Value(std::string("abc")));
  EXPECT_EQ(def("pick"), fdem::Value(std::string("two")));
  EXPECT_EQ(def("scheme"), fdem::Value(std::string("leapfrog")));
  EXPECT_EQ(def("where"), fdem::Value(std::vector<double>{1, -2, 0.5}));
  EXPECT_EQ(def("xs"), fdem::Value(std::vector<double>{0.25, 4}));
  EXPECT_EQ(def("names"), fdem::Value(std::vector<std::string>{"x", "z"}));
  // The narrow member still narrows the range; required keys keep no default.
  EXPECT_EQ(spec.find("small")->range.str(), "[-10, 10]");
  EXPECT_TRUE(spec.find("needed")->required);
  EXPECT_FALSE(spec.find("needed")->default_value.has_value());
}

TEST(DefaultFromMember, ParsesPrintsAndDocumentsAsAnExplicitDefault) {
  // Absent keys take the initial values, also over a struct that starts elsewhere.
  const Initialised a = fdem::parse_case_text<Initialised>("needed: yes", "i.yaml");
  EXPECT_EQ(a.r, 2.5);
  EXPECT_EQ(a.n, 7);
  EXPECT_EQ(a.small, -3);
  EXPECT_TRUE(a.flag);
  EXPECT_EQ(a.text, "abc");
  EXPECT_EQ(a.pick, "two");
  EXPECT_EQ(a.scheme, Scheme::leapfrog);
  EXPECT_EQ(a.where, Point(1, -2, 0.5));
  EXPECT_EQ(a.xs, (std::vector<double>{0.25, 4}));
  EXPECT_EQ(a.names, (std::vector<std::string>{"x", "z"}));
  EXPECT_EQ(input_error([] { fdem::parse_case_text<Initialised>("r: 1", "i.yaml"); }),
            "i.yaml: missing required key 'needed' at top level");
  const Explicit e = fdem::parse_case_text<Explicit>("needed: yes", "e.yaml");
  EXPECT_EQ(fdem::to_yaml(a), fdem::to_yaml(e));
  EXPECT_EQ(fdem::echo_lines(a), fdem::echo_lines(e));
  // The two declarations are the same spec: same reference, same resolved YAML of a case.
  EXPECT_EQ(fdem::reference_markdown<Initialised>("T"), fdem::reference_markdown<Explicit>("T"));
  const char* text = "r: 3\nscheme: central_difference\nwhere: [0, 0, 1]\nnames: []\nneeded: q";
  EXPECT_EQ(fdem::to_yaml(fdem::parse_case_text<Initialised>(text, "i.yaml")),
            fdem::to_yaml(fdem::parse_case_text<Explicit>(text, "e.yaml")));
  // defaults<T>() of a struct declared from its members is the struct as initialised.
  Initialised fresh{};
  fresh.needed = "q";
  Initialised filled = fdem::defaults<Initialised>();
  filled.needed = "q";
  EXPECT_EQ(fdem::to_yaml(filled), fdem::to_yaml(fresh));
}

TEST(DefaultFromMember, AnInvalidInitialValueIsADeclarationError) {
  EXPECT_THROW(fdem::defaults<InitialisedOutOfRange>(), std::logic_error);
  EXPECT_THROW(fdem::defaults<InitialisedNotAChoice>(), std::logic_error);
  EXPECT_THROW(fdem::defaults<InitialisedEnumWithoutName>(), std::logic_error);
  EXPECT_THROW(fdem::defaults<InitialisedOutOfElementRange>(), std::logic_error);
}

TEST(DefaultFromMember, CommandLineHelpShowsTheInitialValue) {
  Initialised o;
  fdem::CommandLine cli("prog", "test program");
  cli.options(o);
  const std::string h = cli.help();
  for (const char* part : {"default 2.5; range (0, inf)", "default 7; range [0, inf)",
                           "flag, default on (--no-flag turns it off)", "default abc",
                           "default two", "default leapfrog", "default [1, -2, 0.5]"})
    EXPECT_NE(h.find(part), std::string::npos) << part << "\n" << h;
}

// ------------------------------------------------------------------ CLI ----

namespace {

struct CookOptions {
  std::string shell, output;
  double radius_mean = 0, radius_spread = 0, volume_fraction = 0, coordination = 0;
  std::int64_t seed = 0;
  bool json = false;
  static void declare(fdem::Section<CookOptions>& s) {
    s.string("shell", &CookOptions::shell, fdem::required, "closed shell (STL/OBJ/OFF)")
        .metavar("file");
    s.real("radius_mean", &CookOptions::radius_mean, fdem::required, fdem::Range::positive(),
           "mean sphere radius [m]");
    s.real("radius_spread", &CookOptions::radius_spread, fdem::required,
           fdem::Range::right_open(0, 1), "relative radius spread");
    s.integer("seed", &CookOptions::seed, fdem::required, fdem::Range::at_least(0), "random seed");
    s.string("output", &CookOptions::output, fdem::required, "packing file (.h5)")
        .short_name('o')
        .metavar("file");
    s.real("volume_fraction", &CookOptions::volume_fraction, 0.6, fdem::Range::open(0, 0.74),
           "target solid fraction");
    s.real("coordination", &CookOptions::coordination, 6, fdem::Range::non_negative(),
           "target mean bonds per sphere");
    s.boolean("json", &CookOptions::json, false, "print a JSON summary");
  }
};

std::vector<std::string> cook_args(std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {
      "--shell", "part.stl", "--radius-mean", "1e-3", "--radius-spread=0.2", "--seed",
      "7",       "-o",       "pack.h5"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

std::string cook_error(const std::vector<std::string>& args) {
  return input_error([&] {
    CookOptions o;
    fdem::CommandLine cli("cooker", "fill a shell");
    cli.options(o);
    std::ostringstream out;
    cli.parse(args, out);
  });
}

} // namespace

TEST(CommandLine, CookerOptions) {
  CookOptions o;
  fdem::CommandLine cli("cooker", "fill a closed shell with bonded spheres");
  cli.options(o);
  std::ostringstream out;
  ASSERT_TRUE(cli.parse(cook_args({"--volume_fraction", "0.55", "--json"}), out));
  EXPECT_EQ(o.shell, "part.stl");
  EXPECT_EQ(o.radius_mean, 1e-3);
  EXPECT_EQ(o.radius_spread, 0.2);
  EXPECT_EQ(o.seed, 7);
  EXPECT_EQ(o.output, "pack.h5");
  EXPECT_EQ(o.volume_fraction, 0.55);
  EXPECT_EQ(o.coordination, 6); // default
  EXPECT_TRUE(o.json);
  EXPECT_TRUE(cli.given("volume-fraction"));
  EXPECT_TRUE(cli.given("radius_mean"));
  EXPECT_FALSE(cli.given("coordination"));
  EXPECT_TRUE(out.str().empty());

  const std::vector<std::string> expected = {
      "--shell part.stl", "--radius-mean 0.001",    "--radius-spread 0.2", "--seed 7",
      "--output pack.h5", "--volume-fraction 0.55", "--coordination 6",    "--json"};
  EXPECT_EQ(cli.echo(), expected);
  std::ostringstream printed;
  cli.print_options(printed);
  EXPECT_EQ(printed.str().rfind("Options used:\n   --shell part.stl\n", 0), 0u) << printed.str();

  // The echo reads back to the same options.
  std::vector<std::string> again;
  for (const auto& line : cli.echo()) {
    const auto space = line.find(' ');
    again.push_back(line.substr(0, space));
    if (space != std::string::npos) again.push_back(line.substr(space + 1));
  }
  CookOptions p;
  fdem::CommandLine cli2("cooker", "");
  cli2.options(p);
  ASSERT_TRUE(cli2.parse(again, out));
  EXPECT_EQ(cli2.echo(), expected);
}

TEST(CommandLine, FlagsAndValueForms) {
  CookOptions o;
  fdem::CommandLine cli("cooker", "");
  cli.options(o);
  std::ostringstream out;
  ASSERT_TRUE(cli.parse({"--shell=s.stl", "--radius-mean=2", "--radius-spread", "0", "--seed=0",
                         "-ox.h5", "--json=false"},
                        out));
  EXPECT_EQ(o.output, "x.h5");
  EXPECT_EQ(o.shell, "s.stl");
  EXPECT_FALSE(o.json);
  EXPECT_EQ(cli.echo().back(), "--no-json");

  ASSERT_TRUE(cli.parse(cook_args({"--no-json"}), out));
  EXPECT_FALSE(o.json);
  ASSERT_TRUE(cli.parse(cook_args({"--json=yes"}), out));
  EXPECT_TRUE(o.json);
  EXPECT_EQ(cook_error(cook_args({"--json=maybe"})),
            "option --json: expected true or false, got 'maybe'");
}

TEST(CommandLine, Errors) {
  EXPECT_EQ(cook_error(cook_args({"--radius-mena", "1"})),
            "unknown option --radius-mena (did you mean --radius-mean?)");
  EXPECT_EQ(cook_error(cook_args({"--volume-fractoin=0.5"})),
            "unknown option --volume-fractoin (did you mean --volume-fraction?)");
  EXPECT_EQ(cook_error(cook_args({"--frobnicate"})),
            "unknown option --frobnicate (see cooker --help)");
  EXPECT_EQ(cook_error(cook_args({"-x"})), "unknown option -x (see cooker --help)");
  EXPECT_EQ(cook_error({"--shell", "a", "--radius-mean", "-1", "--radius-spread", "0", "--seed",
                        "1", "-o", "p"}),
            "option --radius-mean = -1 is out of range (0, inf)");
  EXPECT_EQ(cook_error(cook_args({"--volume-fraction", "0.74"})),
            "option --volume-fraction = 0.74 is out of range (0, 0.74)");
  EXPECT_EQ(cook_error(cook_args({"--coordination", "six"})),
            "option --coordination: expected a real number, got 'six'");
  EXPECT_EQ(cook_error({"--shell", "a", "--radius-mean", "1", "--radius-spread", "0", "--seed",
                        "1.5", "-o", "p"}),
            "option --seed: expected an integer, got '1.5'");
  EXPECT_EQ(cook_error({"--radius-mean", "1", "--radius-spread", "0", "--seed", "1", "-o", "p"}),
            "missing required option --shell (see cooker --help)");
  EXPECT_EQ(cook_error(cook_args({"--coordination"})),
            "option --coordination needs a value <real>");
  EXPECT_EQ(cook_error(cook_args({"--seed", "8"})), "option --seed given more than once");
  EXPECT_EQ(cook_error(cook_args({"extra.stl"})),
            "unexpected argument 'extra.stl': cooker takes no positional arguments (see cooker "
            "--help)");
}

TEST(CommandLine, HelpListsEveryOption) {
  CookOptions o;
  fdem::CommandLine cli("cooker", "fill a closed shell with bonded spheres");
  cli.options(o);
  std::ostringstream out;
  EXPECT_FALSE(cli.parse({"--radius-mean", "1", "--help"}, out));
  const std::string h = out.str();
  EXPECT_EQ(h, cli.help());
  EXPECT_EQ(h.rfind("usage: cooker --shell <file> --radius-mean <real> --radius-spread <real> "
                    "--seed <int> -o <file> [options]\n",
                    0),
            0u)
      << h;
  for (const char* s :
       {"fill a closed shell with bonded spheres", "--shell <file>", "closed shell (STL/OBJ/OFF)",
        "--radius-mean <real>", "required; range (0, inf)", "--radius-spread <real>",
        "range [0, 1)", "--seed <int>", "range [0, inf)", "-o, --output <file>",
        "--volume-fraction <real>", "default 0.6; range (0, 0.74)", "--coordination <real>",
        "default 6; range [0, inf)", "--json", "print a JSON summary", "-h, --help", "--version"})
    EXPECT_NE(h.find(s), std::string::npos) << s << "\n" << h;

  std::ostringstream after_mistake;
  EXPECT_FALSE(cli.parse({"--radius-mena", "1", "-h"}, after_mistake));
  EXPECT_EQ(after_mistake.str(), h);

  std::ostringstream v;
  EXPECT_FALSE(cli.parse({"--version"}, v));
  EXPECT_EQ(v.str().rfind("cooker ", 0), 0u);
}

namespace {
struct RunOptions {
  std::string case_file, output;
  std::vector<std::string> overrides;
  Point gravity;
  std::vector<double> probes;
  static void declare(fdem::Section<RunOptions>& s) {
    s.string("case", &RunOptions::case_file, fdem::required, "case file (YAML)").positional();
    s.string("output", &RunOptions::output, "out", "output folder").short_name('o');
    s.strings("set", &RunOptions::overrides, {}, "override a case-file key, section.key=value")
        .metavar("section.key=value");
    s.vec3("gravity", &RunOptions::gravity, {0, 0, 0}, fdem::Range::any(), "[m/s^2]");
    s.reals("probes", &RunOptions::probes, {}, fdem::Range::non_negative(), "probe times [s]");
  }
};
struct ResumeOptions {
  std::string folder;
  static void declare(fdem::Section<ResumeOptions>& s) {
    s.string("folder", &ResumeOptions::folder, fdem::required, "output folder of the run")
        .positional();
  }
};
} // namespace

TEST(CommandLine, Subcommands) {
  RunOptions run;
  ResumeOptions resume;
  fdem::CommandLine cli("solver", "adaptive FEM/DEM solver");
  cli.command("run", "run a case", run);
  cli.command("resume", "resume a run", resume);
  std::ostringstream out;

  ASSERT_TRUE(cli.parse({"run", "case.yaml", "-o", "out/", "--set", "time.end_time=1",
                         "--set=a.b=[1, 2]", "--gravity", "0,0,-9.81", "--probes", "-0,1e-3"},
                        out));
  EXPECT_EQ(cli.command(), "run");
  EXPECT_EQ(run.case_file, "case.yaml");
  EXPECT_EQ(run.output, "out/");
  EXPECT_EQ(run.overrides, (std::vector<std::string>{"time.end_time=1", "a.b=[1, 2]"}));
  EXPECT_EQ(run.gravity, Point(0, 0, -9.81));
  EXPECT_EQ(run.probes, (std::vector<double>{0, 1e-3}));
  const std::vector<std::string> echo = {"<case> case.yaml",      "--output out/",
                                         "--set time.end_time=1", "--set 'a.b=[1, 2]'",
                                         "--gravity 0,0,-9.81",   "--probes -0,0.001"};
  EXPECT_EQ(cli.echo(), echo);

  ASSERT_TRUE(cli.parse({"resume", "out/"}, out));
  EXPECT_EQ(cli.command(), "resume");
  EXPECT_EQ(resume.folder, "out/");

  auto solver_error = [&](std::vector<std::string> args) {
    return input_error([&] { cli.parse(args, out); });
  };
  EXPECT_EQ(solver_error({"rn", "case.yaml"}),
            "unknown command 'rn' (did you mean run?); commands: run, resume");
  EXPECT_EQ(solver_error({}),
            "missing command: solver takes one of run, resume (see solver --help)");
  EXPECT_EQ(solver_error({"run"}),
            "missing required argument <case> (usage: solver run <case> [options])");
  EXPECT_EQ(solver_error({"run", "a.yaml", "b.yaml"}),
            "unexpected argument 'b.yaml' (see solver run --help)");
  EXPECT_EQ(solver_error({"run", "a.yaml", "--gravity", "0,1"}),
            "option --gravity: expected 3 real numbers separated by commas, got '0,1'");
  EXPECT_EQ(solver_error({"run", "a.yaml", "--probes", "1,-1"}),
            "option --probes = -1 is out of range [0, inf)");

  std::ostringstream h;
  EXPECT_FALSE(cli.parse({"--help"}, h));
  for (const char* s : {"usage: solver <command> [options]", "adaptive FEM/DEM solver", "run",
                        "run a case", "resume", "resume a run"})
    EXPECT_NE(h.str().find(s), std::string::npos) << s << "\n" << h.str();
  std::ostringstream hr;
  EXPECT_FALSE(cli.parse({"run", "--help"}, hr));
  EXPECT_EQ(hr.str(), cli.help("run"));
  for (const char* s : {"usage: solver run <case> [options]", "<case>", "case file (YAML)",
                        "-o, --output <string>", "default out", "--set <section.key=value>",
                        "repeatable", "--gravity <x,y,z>", "--probes <real,...>"})
    EXPECT_NE(hr.str().find(s), std::string::npos) << s << "\n" << hr.str();
}

TEST(CommandLine, DashDashEndsOptions) {
  ResumeOptions resume;
  fdem::CommandLine cli("solver", "");
  cli.command("resume", "", resume);
  std::ostringstream out;
  ASSERT_TRUE(cli.parse({"resume", "--", "--odd-folder"}, out));
  EXPECT_EQ(resume.folder, "--odd-folder");
}
