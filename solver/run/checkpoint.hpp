#pragma once
// Checkpoint files (`solver run --checkpoint-every T`, `solver resume out/`).
//
// <out>/checkpoint.h5 holds everything a run needs to continue bitwise as if it had not
// stopped: the resolved case (YAML text) and the case directory, the simulation's state
// (Simulation::save_state: the coupled model's FE and DE state with broken beams, its
// coupling and energy books, and the remesher's packing seed that drives every later event), the
// time loop's counters and the results writer's history, events and frames so far. Layout:
//   attributes on /:  format = "fdem checkpoint", format_version = 2, version, config,
//                     case_dir, seed, time, step, attributes_crc32
//   /state/<entry>    one dataset per StateArchive entry (1-D; attribute `shape` unless
//                     scalar, attribute `scalar` = 1 for scalars; attributes_crc32)
//   /frames/<k>       the results' frames, copied (attributes time, attributes_crc32)
// Checksums (docs/reliability.md): every non-empty dataset carries HDF5's Fletcher32
// checksum and every object with attributes a seal of them (h5::File::seal_attributes).
// read_checkpoint checks all of them, the frames' data included, before resuming: a
// flipped bit anywhere in a stored value is an InputError naming the dataset or
// attribute, never a resumed run with other results. Format 1 (before the checksums) is
// refused by its version; rerun from the case file.
// It is written through write_atomically: a kill at any moment leaves the previous
// checkpoint (or none) in place, never a torn one. For the test of exactly that, the
// environment variable FDEM_TEST_KILL_IN_CHECKPOINT=n makes the process SIGKILL itself in
// the middle of writing its n-th checkpoint (after the state, before the frames).
#include "solver/common/state_archive.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace fdem {

class ResultsWriter;
namespace h5 {
class File;
}

struct CheckpointHeader {
  std::string version;
  std::string config;   // resolved case file
  std::string case_dir; // absolute: relative paths of the case resolve against it
  std::uint64_t seed = 0;
  double time = 0.0;
  Index step = 0;
};

std::filesystem::path checkpoint_path(const std::filesystem::path& out_dir);

void write_checkpoint(const std::filesystem::path& file, const CheckpointHeader& header,
                      const StateArchive& state, const ResultsWriter& writer);

struct Checkpoint {
  CheckpointHeader header;
  StateArchive state;
  std::shared_ptr<h5::File> file; // open, for the frames (/frames)
};

// InputError (naming the file) if it is missing, not a checkpoint, of another format
// version or damaged.
Checkpoint read_checkpoint(const std::filesystem::path& file);
// The header alone (same checks), without reading the state.
CheckpointHeader read_checkpoint_header(const std::filesystem::path& file);

// The archive as datasets under `group`, and back.
void write_archive(h5::File& file, const std::string& group, const StateArchive& archive);
StateArchive read_archive(const h5::File& file, const std::string& group);

} // namespace fdem
