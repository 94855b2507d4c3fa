// Faults a user or the machine inflicts on a run (docs/reliability.md, "Faults and what the
// programs do"): a full disk or a file-size limit, a second run into the same directory, a
// stale checkpoint, SIGINT/SIGTERM, the temporaries of killed runs, runaway sizes and
// paths that are not files. Each is produced for real (tmpfs, ulimit -f, a second
// process, a signal) against the built programs, with values the code was not tuned on.

#include "program_run.hpp"
#include "scratch_files.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

using fdem::test::expect_refused;
using fdem::test::Outcome;
using fdem::test::read_bytes;
using fdem::test::run;
using fdem::test::scratch;
using fdem::test::write_bytes;

const std::string kSolver = FDEM_SOLVER_BIN;
const std::string kCooker = FDEM_COOKER_BIN;
const fs::path kData = FDEM_DATA_DIR;
// 700 H8, 775 steps, 4 frames: a fraction of a second.
const std::string kBar = (kData / "cases" / "small" / "01_coupled_bar_fe.yaml").string();

std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename() != ".lock") names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

// Nothing half-written: no .partial, no temporary.
void expect_nothing_partial(const fs::path& dir, const std::string& what) {
  for (const std::string& name : listing(dir)) {
    EXPECT_EQ(name.find(".partial"), std::string::npos) << what << ": " << joined(listing(dir));
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << what << ": " << joined(listing(dir));
  }
}

bool has_line(const Outcome& o, const std::string& needle) {
  for (const auto& l : o.lines)
    if (l.find(needle) != std::string::npos) return true;
  return false;
}

// A pid no process has now.
pid_t dead_pid() {
  for (pid_t p = 4'000'000; p > 1000; p -= 7919)
    if (::kill(p, 0) != 0 && errno == ESRCH) return p;
  return -1;
}

// ---- full disks --------------------------------------------------------------

// ulimit -f at several sizes, each cutting a different write (the first frame, a
// checkpoint, the final history): exit 1 with the reason, the previous complete results
// untouched, nothing partial left.
TEST(Faults, AFileSizeLimitStopsTheRunCleanlyAndKeepsThePreviousResults) {
  const fs::path out = scratch("out");
  const Outcome first =
      run(kSolver, "run " + kBar + " -o " + out.string() + " --set output.frames=2");
  ASSERT_EQ(first.exit_code, 0) << first.text();
  const std::string before = read_bytes(out / "results.h5") + read_bytes(out / "summary.json");
  for (const int kb : {150, 420, 610, 950}) {
    const Outcome o = run(kSolver,
                          "run " + kBar + " -o " + out.string() +
                              " --set output.frames=9 --checkpoint-every 2.7e-5 --overwrite",
                          "", "ulimit -f " + std::to_string(kb) + "; ");
    const std::string what = "ulimit -f " + std::to_string(kb);
    EXPECT_EQ(o.exit_code, 1) << what << "\n" << o.text();
    EXPECT_TRUE(has_line(o, "File too large") || has_line(o, "file-size limit")) << o.text();
    EXPECT_EQ(read_bytes(out / "results.h5") + read_bytes(out / "summary.json"), before) << what;
    expect_nothing_partial(out, what);
  }
}

// A real full file system (a small tmpfs; skipped where mounting is not allowed).
TEST(Faults, AFullDiskStopsTheRunCleanly) {
  const fs::path mnt = scratch("tmpfs");
  fs::create_directories(mnt);
  for (const int kb : {240, 770, 1700}) {
    const std::string size = "size=" + std::to_string(kb) + "k";
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, size.c_str()) != 0)
      GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
    const fs::path out = mnt / "out";
    const Outcome o = run(kSolver, "run " + kBar + " -o " + out.string() +
                                       " --set output.frames=7 --checkpoint-every 3.3e-5");
    const std::string what = "tmpfs " + size;
    EXPECT_EQ(o.exit_code, 1) << what << "\n" << o.text();
    EXPECT_TRUE(has_line(o, "No space left on device")) << what << "\n" << o.text();
    EXPECT_FALSE(fs::exists(out / "results.h5")) << what;
    expect_nothing_partial(out, what);
    ::umount(mnt.c_str());
  }
}

// ---- the output directory ----------------------------------------------------------

TEST(Faults, ASecondRunIntoADirectoryInUseIsRefusedAndTheFirstFinishes) {
  const fs::path out = scratch("out"), rc = scratch("first.rc");
  fs::remove_all(out);
  fs::remove(rc);
  // The first run long enough to be caught running (about 20 000 steps).
  const std::string first =
      "(FDEM_LOG_LEVEL=error " + kSolver + " run " + kBar + " -o " + out.string() +
      " --set time.end_time=2.6e-3 >/dev/null 2>&1; echo $? > " + rc.string() + ") &";
  ASSERT_EQ(std::system(first.c_str()), 0);
  for (int i = 0; i < 200 && !fs::exists(out / "results.h5.partial"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(out / "results.h5.partial"));
  const Outcome second = run(kSolver, "run " + kBar + " -o " + out.string());
  expect_refused(second, kSolver, {out.string(), "in use by another solver run (pid "}, "second");
  const Outcome resume = run(kSolver, "resume " + out.string());
  expect_refused(resume, kSolver, {"in use by another solver run"}, "resume");
  // A few seconds in a release build, a minute or more under AddressSanitizer.
  for (int i = 0; i < 12000 && read_bytes(rc).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(read_bytes(rc), "0\n");
  EXPECT_EQ(listing(out),
            (std::vector<std::string>{"results.h5", "results.xdmf", "results_beams.xdmf",
                                      "results_de.xdmf", "results_fe.xdmf", "summary.json"}));
}

TEST(Faults, ACheckpointOfAnotherCaseIsNeverLeftBesideNewResults) {
  const fs::path out = scratch("out"), other = scratch("other");
  fs::remove_all(out);
  fs::remove_all(other);
  ASSERT_EQ(
      run(kSolver, "run " + kBar + " -o " + out.string() + " --checkpoint-every 4.1e-5").exit_code,
      0);
  const std::string checkpoint = read_bytes(out / "checkpoint.h5");
  // Another case (other settings) into the same directory: refused, nothing touched.
  const std::string changed = " --set material.young=187e9";
  const Outcome refused = run(kSolver, "run " + kBar + changed + " -o " + out.string());
  expect_refused(refused, kSolver, {"checkpoint.h5", "another case", "--overwrite"}, "stale");
  EXPECT_EQ(read_bytes(out / "checkpoint.h5"), checkpoint);
  // With --overwrite the old checkpoint goes, so resume has nothing to replace results with.
  ASSERT_EQ(
      run(kSolver, "run " + kBar + changed + " -o " + out.string() + " --overwrite").exit_code, 0);
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5"));
  expect_refused(run(kSolver, "resume " + out.string()), kSolver, {"no checkpoint"}, "resume");
  // A checkpoint brought in beside results of another case: resume refuses.
  fs::create_directories(other);
  write_bytes("other/checkpoint.h5", checkpoint);
  fs::copy_file(scratch("other/checkpoint.h5"), out / "checkpoint.h5");
  const Outcome mismatch = run(kSolver, "resume " + out.string());
  expect_refused(mismatch, kSolver, {"results.h5", "another case"}, "mismatch");
  // The same case again: its old checkpoint is superseded, not refused.
  ASSERT_EQ(run(kSolver, "run " + kBar + " -o " + other.string()).exit_code, 0);
  EXPECT_FALSE(fs::exists(other / "checkpoint.h5"));
}

TEST(Faults, TemporariesOfKilledRunsAreRemovedAndThoseOfLiveOnesKept) {
  const fs::path out = scratch("out");
  fs::remove_all(out);
  fs::create_directories(out);
  const pid_t dead = dead_pid();
  ASSERT_GT(dead, 0);
  const std::string stale = "checkpoint.h5.tmp-" + std::to_string(dead);
  const std::string live = "summary.json.tmp-" + std::to_string(::getppid());
  write_bytes("out/" + stale, "left by a killed run");
  write_bytes("out/" + live, "being written by a live process");
  ASSERT_EQ(run(kSolver, "run " + kBar + " -o " + out.string()).exit_code, 0);
  EXPECT_FALSE(fs::exists(out / stale));
  EXPECT_TRUE(fs::exists(out / live));
}

// ---- signals -------------------------------------------------------------------

// Starts a long run in the background, signals it once it is stepping, and returns its
// exit code and stderr.
Outcome signalled(const fs::path& out, int sig, const std::string& extra) {
  const fs::path err = scratch("signalled.err"), pidfile = scratch("signalled.pid"),
                 rc = scratch("signalled.rc");
  fs::remove(rc);
  // A shell starts background jobs with SIGINT ignored, which the solver respects; perl
  // restores the default disposition, as a terminal's foreground job has it.
  const std::string cmd = "(FDEM_LOG_LEVEL=warn perl -e '$SIG{INT}=\"DEFAULT\"; exec @ARGV' " +
                          kSolver + " run " + kBar + " -o " + out.string() +
                          " --set time.end_time=4e-3" + extra + " >/dev/null 2>" + err.string() +
                          " & echo $! > " + pidfile.string() + "; wait $!; echo $? > " +
                          rc.string() + ") &";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  for (int i = 0; i < 200 && !fs::exists(out / "results.h5.partial"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t pid = static_cast<pid_t>(std::stol(read_bytes(pidfile)));
  ::kill(pid, sig);
  for (int i = 0; i < 1200 && read_bytes(rc).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  Outcome o;
  o.exit_code = std::stoi(read_bytes(rc));
  std::istringstream in(read_bytes(err));
  for (std::string line; std::getline(in, line);) o.lines.push_back(line);
  return o;
}

TEST(Faults, SigtermStopsBetweenStepsWithACheckpointThatResumes) {
  const fs::path out = scratch("out");
  fs::remove_all(out);
  const Outcome o = signalled(out, SIGTERM, " --checkpoint-every 2.3e-4");
  EXPECT_EQ(o.exit_code, 128 + SIGTERM) << o.text();
  EXPECT_TRUE(has_line(o, "solver: stopped: SIGTERM at t = ")) << o.text();
  EXPECT_TRUE(has_line(o, "checkpoint written")) << o.text();
  EXPECT_EQ(listing(out), std::vector<std::string>{"checkpoint.h5"});
  const Outcome resumed = run(kSolver, "resume " + out.string());
  EXPECT_EQ(resumed.exit_code, 0) << resumed.text();
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

TEST(Faults, SigintWithoutCheckpointsSaysSoAndLeavesNothing) {
  const fs::path out = scratch("out");
  fs::remove_all(out);
  const Outcome o = signalled(out, SIGINT, "");
  EXPECT_EQ(o.exit_code, 128 + SIGINT) << o.text();
  EXPECT_TRUE(has_line(o, "SIGINT at t = ")) << o.text();
  EXPECT_TRUE(has_line(o, "no checkpoint")) << o.text();
  EXPECT_TRUE(listing(out).empty()) << joined(listing(out));
}

// ---- the divergence guard ------------------------------------------------------

TEST(Faults, AnInitialVelocityIsEnergyThatWentInNotADivergence) {
  // Rigid flight (no condition): energy conserved to round-off.
  const fs::path flight = scratch("flight");
  const Outcome free = run(kSolver, "run " + kBar + " -o " + flight.string() +
                                        " --set initial_velocity=[0.7,-1.3,2.1]"
                                        " --set boundary_conditions=[]");
  ASSERT_EQ(free.exit_code, 0) << free.text();
  const std::string summary = read_bytes(flight / "summary.json");
  const std::size_t at = summary.find("\"energy_balance_error\": ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(std::stod(summary.substr(at + 24)), 1e-9) << summary;
  // Clamped and pulled with an initial velocity: runs to the end.
  const Outcome clamped = run(kSolver, "run " + kBar + " -o " + scratch("clamped").string() +
                                           " --set initial_velocity=[0,0.4,-3.2]");
  EXPECT_EQ(clamped.exit_code, 0) << clamped.text();
}

// ---- runaway sizes and paths that are not files --------------------------------

TEST(Faults, RunawayStepCountsAreRefusedAtOnce) {
  const fs::path out = scratch("out");
  fs::remove_all(out);
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"--checkpoint-every 3e-250", {"--checkpoint-every", "shorter than the time step"}},
      {"--set time.end_time=4e222", {"time.max_steps"}},
      {"--set material.young=7e260", {"time.max_steps"}},
      {"--set time.max_steps=600", {"time.max_steps = 600"}},
  };
  for (const auto& [args, needles] : cases) {
    const Outcome o = run(kSolver, "run " + kBar + " -o " + out.string() + " " + args);
    expect_refused(o, kSolver, needles, args);
    EXPECT_LT(o.seconds, 20.0) << args;
    EXPECT_FALSE(fs::exists(out / "results.h5")) << args;
  }
}

TEST(Faults, InputsThatAreNotRegularFilesAreNamedForWhatTheyAre) {
  const fs::path out = scratch("out");
  const fs::path fifo = scratch("case.fifo");
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(run(kSolver, "run /dev/urandom -o " + out.string()), kSolver,
                 {"/dev/urandom", "character device", "case file"}, "device");
  const Outcome f = run(kSolver, "run " + fifo.string() + " -o " + out.string());
  expect_refused(f, kSolver, {"FIFO", "case file"}, "fifo");
  EXPECT_LT(f.seconds, 20.0);
  expect_refused(run(kSolver, "run " + kData.string() + " -o " + out.string()), kSolver,
                 {"is a directory", "case file"}, "directory");
  // A directory as the mesh file, a missing calibration cache.
  const fs::path mesh_dir = scratch("mesh.msh");
  fs::create_directories(mesh_dir);
  expect_refused(run(kSolver, "run " + kBar + " -o " + out.string() +
                                  " --set mesh.source=file --set mesh.file=" + mesh_dir.string()),
                 kSolver, {"is a directory", "mesh file"}, "mesh directory");
  const std::string coupled = (kData / "cases" / "small" / "01_coupled_bar.yaml").string();
  expect_refused(run(kSolver, "run " + coupled + " -o " + out.string() +
                                  " --set de.calibration_cache=" + scratch("none.h5").string()),
                 kSolver, {"none.h5", "no such file", "calibrate --E"}, "no cache");
}

TEST(Faults, OutputPathsThatCannotBeCreatedSayWhy) {
  const fs::path file = write_bytes("a_file", "x");
  expect_refused(run(kSolver, "run " + kBar + " -o " + (file / "out").string()), kSolver,
                 {"cannot create output directory", "Not a directory"}, "under a file");
  const std::string long_name(280, 'q');
  expect_refused(run(kSolver, "run " + kBar + " -o " + scratch(long_name).string()), kSolver,
                 {"File name too long"}, "long name");
  // The cooker checks its output before it packs.
  const std::string cook = " --shell " + (kData / "shells" / "bracket.stl").string() +
                           " --radius-mean 1e-4 --radius-spread 0.25 --seed 2 --quality-samples 0";
  const Outcome under_file = run(kCooker, cook + " -o " + (file / "p.h5").string());
  expect_refused(under_file, kCooker, {"cannot write", "Not a directory"}, "cooker under a file");
  expect_refused(run(kCooker, cook + " -o " + scratch(long_name + ".h5").string()), kCooker,
                 {"File name too long"}, "cooker long name");
}

TEST(Faults, BadNumbersAndTextAreRefusedWithWhatIsAllowed) {
  const fs::path out = scratch("out");
  fs::remove_all(out);
  expect_refused(
      run(kSolver, "run " + kBar + " -o " + out.string() + " --set material.density=3e-290"),
      kSolver, {"no stable time step", "material.density"}, "density");
  const std::string coupled = (kData / "cases" / "small" / "01_coupled_bar.yaml").string();
  expect_refused(
      run(kSolver, "run " + coupled + " -o " + out.string() + " --set de.radius_mean=3e-318"),
      kSolver, {"de.radius_mean", "at least 1e-9 m"}, "radius");
  // Not UTF-8 (a Latin-1 e-acute in the title, on line 2).
  std::string text = read_bytes(kBar);
  text = "# a case\ntitle: r\xe9sum\xe9\n" + text.substr(text.find("mesh:"));
  const fs::path latin1 = write_bytes("latin1.yaml", text);
  expect_refused(run(kSolver, "run " + latin1.string() + " -o " + out.string()), kSolver,
                 {"latin1.yaml:2:9", "not UTF-8"}, "latin-1");
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  // Oversubscribed threads: said, and the run goes on.
  const Outcome many =
      run(kSolver, "run " + kBar + " -o " + out.string() + " --threads 97", "FDEM_LOG_LEVEL=warn");
  EXPECT_EQ(many.exit_code, 0) << many.text();
  EXPECT_TRUE(has_line(many, "--threads 97 is more than the")) << many.text();
}

TEST(Faults, TheCookerNeverWritesOverItsInput) {
  const std::string shell = read_bytes(kData / "shells" / "cube.stl");
  const fs::path stl = write_bytes("part.stl", shell);
  const fs::path link = scratch("link.stl");
  fs::remove(link);
  fs::create_symlink(stl, link);
  const std::string args = " --radius-mean 2e-3 --radius-spread 0.25 --seed 4 --quality-samples 0";
  expect_refused(run(kCooker, "--shell " + stl.string() + args + " -o " + stl.string()), kCooker,
                 {"it is the input shell"}, "same path");
  expect_refused(run(kCooker, "--shell " + link.string() + args + " -o " + stl.string()), kCooker,
                 {"it is the input shell"}, "through a link");
  EXPECT_EQ(read_bytes(stl), shell);
  // NaN in an OBJ vertex: named by its line.
  const fs::path obj =
      write_bytes("nan.obj", "# tetra\nv 0 0 0\nv 1 0 0\nv 0 1 -nan\nv 0 0 1\nf 1 3 2\nf 1 2 4\n"
                             "f 1 4 3\nf 2 3 4\n");
  expect_refused(run(kCooker, "--shell " + obj.string() + args + " -o " + scratch("t.h5").string()),
                 kCooker, {"nan.obj:4:", "three finite coordinates"}, "nan");
}

} // namespace
