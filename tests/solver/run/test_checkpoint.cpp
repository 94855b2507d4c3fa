// Checkpoint/restart, divergence detection and thread-count reproducibility:
// a run killed (SIGKILL) in the middle of writing a checkpoint resumes from the previous
// one and ends bitwise identical to an uninterrupted run, across substitution events; two
// threads give the same bits as one; a collapsing mesh stops with a divergence message and
// a resumable last-good checkpoint; a damaged checkpoint is refused with exit 2, and so
// is one with a single flipped bit in a stored value (its checksums, docs/reliability.md).
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/run/checkpoint.hpp"
#include "tests/shared/io/flip_bit.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace fdem;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = fs::path(FDEM_TEST_TMP) / "checkpoint";

// CTest runs each test in its own process, several at once: every test works in a
// directory of its own so that none removes or overwrites another's files.
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = kRoot / (std::string(info->test_suite_name()) + "." + info->name());
  return dir;
}
const fs::path kCases = fs::path(FDEM_DATA_DIR) / "cases";

struct Outcome {
  int exit_code = -1; // -1 when killed by a signal
  int signal = 0;
  std::string output;
};

Outcome solver(const std::string& args, const std::string& env = "") {
  const fs::path log = test_dir() / "log.txt";
  const std::string cmd =
      env + " " + std::string(FDEM_SOLVER_BIN) + " " + args + " > " + log.string() + " 2>&1";
  const int s = std::system(cmd.c_str());
  Outcome o;
  // The shell reports a child killed by signal n as exit status 128 + n.
  if (WIFEXITED(s) && WEXITSTATUS(s) > 128) {
    o.signal = WEXITSTATUS(s) - 128;
  } else if (WIFSIGNALED(s)) {
    o.signal = WTERMSIG(s);
  } else {
    o.exit_code = WEXITSTATUS(s);
  }
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  o.output = ss.str();
  return o;
}

// The reduced notched plate, shortened and with a lower substitution threshold so that
// its first events (t ≈ 2.2 ms) come after the first checkpoint (1 ms).
std::string plate_args(const fs::path& out, int threads) {
  return (kCases / "small" / "02_notched_plate.yaml").string() + " -o " + out.string() +
         " --threads " + std::to_string(threads) +
         " --set remesh.threshold=0.003 --set time.end_time=0.0025 --set de.radius_mean=0.025"
         " --set output.frames=5 --checkpoint-every 0.001";
}

// Everything a results file holds, by dataset path, except wall-clock timings.
std::map<std::string, std::vector<double>> results_data(const fs::path& file) {
  std::map<std::string, std::vector<double>> out;
  const h5::File f = h5::File::open_read(file);
  std::function<void(const std::string&)> walk = [&](const std::string& g) {
    for (const std::string& c : f.children(g)) {
      const std::string p = g == "/" ? "/" + c : g + "/" + c;
      if (f.is_group(p)) {
        walk(p);
        continue;
      }
      if (p.find("seconds") != std::string::npos) continue;
      const auto t = f.element_type(p);
      const bool flat = f.shape(p).size() == 1;
      const auto read = [&]<class T>(T) {
        std::vector<double> v;
        if (flat) {
          for (T x : f.read_vector<T>(p, h5::Dim("n"))) v.push_back(static_cast<double>(x));
        } else {
          const auto m = f.read_matrix<T>(p, h5::Dim("r"), h5::Dim("c"));
          for (Index k = 0; k < m.size(); ++k) v.push_back(static_cast<double>(m.data()[k]));
        }
        return v;
      };
      if (t.element_class == h5::ElementClass::floating)
        out[p] = read(double{});
      else if (t.bytes == 8)
        out[p] = read(std::int64_t{});
      else
        out[p] = read(std::uint8_t{});
    }
  };
  walk("/");
  return out;
}

// Every dataset's values bit for bit (a broken beam's axial strain is NaN, which == would
// call different from itself).
bool same_bits(const std::map<std::string, std::vector<double>>& a,
               const std::map<std::string, std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (auto i = a.begin(), j = b.begin(); i != a.end(); ++i, ++j)
    if (i->first != j->first || i->second.size() != j->second.size() ||
        (!i->second.empty() &&
         std::memcmp(i->second.data(), j->second.data(), i->second.size() * sizeof(double)) != 0))
      return false;
  return true;
}

StateArchive state_without_timings(const fs::path& file) {
  StateArchive a = read_checkpoint(file).state;
  StateArchive out;
  for (const auto& [name, e] : a.entries()) {
    if (name.find("seconds") != std::string::npos || name == "run/writer/events") continue;
    out.insert(name, e);
  }
  // Event columns without their timings (0–3: time and counts, 8: energy jump).
  const std::vector<double> ev = a.doubles("run/writer/events");
  std::vector<double> kept;
  for (std::size_t k = 0; k + 9 <= ev.size(); k += 9)
    kept.insert(kept.end(), {ev[k], ev[k + 1], ev[k + 2], ev[k + 3], ev[k + 8]});
  out.put("run/writer/events", std::span<const double>(kept));
  return out;
}

void expect_same_run(const fs::path& a, const fs::path& b) {
  const StateArchive sa = state_without_timings(checkpoint_path(a));
  const StateArchive sb = state_without_timings(checkpoint_path(b));
  const std::vector<std::string> diff = sa.differences(sb);
  EXPECT_TRUE(diff.empty()) << diff.size() << " state entries differ, first " << diff.front();
  EXPECT_GT(sa.entries().size(), 80u);
  EXPECT_TRUE(sa.has("sim/de/model/position")); // the runs did substitute
}

class Restart : public ::testing::Test {
protected:
  void SetUp() override {
    tmp_ = test_dir();
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
    reference_ = solver("run " + plate_args(tmp_ / "reference", 1));
  }
  fs::path tmp_;
  Outcome reference_;
};

} // namespace

TEST(StateArchive, RoundTripsThroughHdf5Bitwise) {
  const fs::path tmp = test_dir();
  fs::create_directories(tmp);
  StateArchive a;
  a.put_scalar("x/time", 0.1 + 0.2);
  a.put_index("x/steps", -7);
  MatX3d m(2, 3);
  m << 1e-300, -0.0, 3, std::numeric_limits<double>::denorm_min(), 5, 6;
  a.put_matrix("y/m", m);
  a.put("y/empty", std::span<const double>());
  const std::vector<std::uint8_t> flags{0, 1, 255};
  a.put("z/flags", std::span<const std::uint8_t>(flags));
  a.put_text("z/names", "hold\npull\n");
  const fs::path file = tmp / "archive.h5";
  {
    h5::File f = h5::File::create(file);
    write_archive(f, "/state", a);
    f.close();
  }
  const StateArchive b = read_archive(h5::File::open_read(file), "/state");
  EXPECT_TRUE(a == b) << a.differences(b).size() << " entries differ";
  EXPECT_EQ(b.matrix<MatX3d>("y/m")(1, 0), std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(b.text("z/names"), "hold\npull\n");
  EXPECT_THROW(b.scalar("y/m"), InputError);
  EXPECT_THROW(b.index("x/time"), InputError);
  EXPECT_THROW(b.doubles("missing"), InputError);
}

TEST_F(Restart, KilledDuringAWriteResumesBitwiseAcrossEvents) {
  ASSERT_EQ(reference_.exit_code, 0) << reference_.output;
  ASSERT_NE(reference_.output.find("substitution at"), std::string::npos)
      << "the reduced case no longer substitutes: the test would not cross an event";
  const fs::path out = tmp_ / "killed";
  // Killed while writing its second checkpoint (t = 2 ms, before the first event).
  const Outcome killed = solver("run " + plate_args(out, 1), "FDEM_TEST_KILL_IN_CHECKPOINT=2");
  ASSERT_EQ(killed.signal, 9) << killed.output;
  EXPECT_EQ(killed.output.find("substitution at"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  bool torn = false;
  for (const auto& e : fs::directory_iterator(out))
    torn |= e.path().filename().string().rfind("checkpoint.h5.tmp-", 0) == 0;
  EXPECT_TRUE(torn) << "the kill did not happen during a write";
  const Checkpoint first = read_checkpoint(checkpoint_path(out));
  EXPECT_NEAR(first.header.time, 1e-3, 2e-6); // the previous, complete one

  const Outcome resumed = solver("resume " + out.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("substitution at"), std::string::npos);
  expect_same_run(tmp_ / "reference", out);
  const auto ra = results_data(tmp_ / "reference" / "results.h5");
  const auto rb = results_data(out / "results.h5");
  EXPECT_GT(ra.size(), 20u);
  EXPECT_TRUE(same_bits(ra, rb)) << "results.h5 differ";
  // The frames came from the checkpoint, whose seals stay there.
  EXPECT_FALSE(
      h5::File::open_read(out / "results.h5").has_attribute("/frames/0", h5::attributes_checksum));
}

TEST_F(Restart, TwoThreadsGiveTheBitsOfOne) {
  ASSERT_EQ(reference_.exit_code, 0) << reference_.output;
  const fs::path out = tmp_ / "two_threads";
  const Outcome two = solver("run " + plate_args(out, 2));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  expect_same_run(tmp_ / "reference", out);
  EXPECT_TRUE(
      same_bits(results_data(tmp_ / "reference" / "results.h5"), results_data(out / "results.h5")));
}

TEST_F(Restart, DamagedCheckpointIsRefusedWithExit2) {
  ASSERT_EQ(reference_.exit_code, 0) << reference_.output;
  const fs::path out = tmp_ / "damaged";
  fs::create_directories(out);
  const auto size = fs::file_size(checkpoint_path(tmp_ / "reference"));
  {
    std::ifstream in(checkpoint_path(tmp_ / "reference"), std::ios::binary);
    std::string bytes(size / 2, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    std::ofstream(checkpoint_path(out), std::ios::binary) << bytes;
  }
  const Outcome o = solver("resume " + out.string());
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("checkpoint.h5"), std::string::npos) << o.output;
  const Outcome none = solver("resume " + (tmp_ / "nowhere").string());
  EXPECT_EQ(none.exit_code, 2) << none.output;
  EXPECT_NE(none.output.find("no checkpoint"), std::string::npos) << none.output;
}

TEST_F(Restart, FlippedBitIsRefusedWithExit2NamingWhatFailed) {
  ASSERT_EQ(reference_.exit_code, 0) << reference_.output;
  const fs::path good = checkpoint_path(tmp_ / "reference");
  const Checkpoint intact = read_checkpoint(good);
  ASSERT_TRUE(intact.state.has("sim/de/model/velocity"));
  const std::string why = "(the file was changed or damaged after it was written)";
  // In a resumed run's state (a DE velocity's low mantissa bit), in the time loop's
  // counters (an exponent bit), and in a frame that only gets copied to results.h5.
  const struct {
    const char* dataset;
    std::uint64_t byte;
    int bit;
  } flips[] = {{"/state/sim/de/model/velocity", 8 * 7 + 1, 2},
               {"/state/run/next_checkpoint", 6, 4},
               {"/frames/2/fe/displacement", 8 * 40 + 3, 7}};
  int k = 0;
  for (const auto& flip : flips) {
    const fs::path out = tmp_ / ("flipped_" + std::to_string(k++));
    fs::create_directories(out);
    fs::copy_file(good, checkpoint_path(out));
    const auto [at, size] = fdem::testing::first_chunk(checkpoint_path(out), flip.dataset);
    ASSERT_LT(flip.byte, size) << flip.dataset;
    fdem::testing::flip_bit(checkpoint_path(out), at + flip.byte, flip.bit);
    const std::string expected =
        checkpoint_path(out).string() + ": dataset " + flip.dataset + " fails its checksum " + why;
    try {
      (void)read_checkpoint(checkpoint_path(out));
      ADD_FAILURE() << flip.dataset << ": the damaged checkpoint was read";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), expected);
    }
    const Outcome o = solver("resume " + out.string());
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find(expected), std::string::npos) << o.output;
    EXPECT_FALSE(fs::exists(out / "results.h5"));
  }
  // A header attribute: the case directory the resumed run resolves its paths against
  // (its bytes are found once in the file: flip_bit.hpp).
  const fs::path out = tmp_ / "flipped_case_dir";
  fs::create_directories(out);
  fs::copy_file(good, checkpoint_path(out));
  const std::uint64_t at =
      fdem::testing::unique_offset(checkpoint_path(out), intact.header.case_dir);
  fdem::testing::flip_bit(checkpoint_path(out), at + intact.header.case_dir.size() - 2, 1);
  const Outcome o = solver("resume " + out.string());
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find(checkpoint_path(out).string() +
                          ": attribute case_dir of / fails its checksum " + why),
            std::string::npos)
      << o.output;
}

TEST(Divergence, CollapsingMeshStopsWithTheWorstElementAndALastGoodState) {
  const fs::path tmp = test_dir();
  fs::create_directories(tmp);
  const fs::path out = tmp / "collapse";
  fs::remove_all(out);
  // A bar whose end is driven into it at 2 km/s: the end elements fold within a few
  // dozen steps (far beyond what a linear model means).
  const fs::path case_file = tmp / "collapse.yaml";
  std::ofstream(case_file) << R"(title: collapse
mesh: {source: box, lo: [0, 0, 0], hi: [0.01, 0.01, 0.1], cells: [2, 2, 20]}
material: {young: 200e9, poisson: 0.3, density: 8000}
time: {end_time: 1e-4}
boundary_conditions:
  - {name: hold, kind: fixed, select: plane, point: [0, 0, 0], normal: [0, 0, 1], components: [x, y, z]}
  - {name: push, kind: velocity, select: plane, point: [0, 0, 0.1], normal: [0, 0, 1], components: [z], function: constant, value: -2000}
)";
  const Outcome o = solver("run " + case_file.string() + " -o " + out.string());
  EXPECT_EQ(o.exit_code, 1) << o.output;
  EXPECT_NE(o.output.find("divergence at step"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("inverted"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("most distorted element"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(out / "results.h5"));
  ASSERT_TRUE(fs::exists(out / "last_good.h5")) << o.output;
  const Checkpoint good = read_checkpoint(out / "last_good.h5");
  EXPECT_GE(good.header.step, 0);
  EXPECT_LT(good.header.time, 1e-4);
}
