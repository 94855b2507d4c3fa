#pragma once
// The solver's results: `<out>/results.h5`, `<out>/results.xdmf`
// (ParaView opens the whole run: FE part, DE part and beams, broken flags, over
// time) and `<out>/summary.json`.
//
// Frames go to `<out>/results.h5.partial` as they come, so a long run does not keep them
// in memory; history and events are kept in memory (they are small) and written by
// finish(), which then writes the .xdmf and summary.json to temporaries and replaces the
// three files together once all are complete (write_atomically_together), so a full disk
// leaves the previous results as they were. Opening a writer removes only a stale
// .partial (of a killed run): results of a previous run in the same directory stay
// untouched until finish() replaces them. A writer destroyed unfinished (the run failed
// or stopped) removes its own .partial.
//
// Layout of results.h5 (docs/results_format.md has the full table):
//   attributes on /:            version, config (resolved case file, YAML text), seed,
//                               format = "fdem solver results", format_version = 1
//   /history/...                every dataset present, 0-length when no row was added;
//                               groups reaction/ and series/ always present
//   /history/series/<name>      (T, k) any extra per-output-time series (interface
//                               probes, coupling work, ...), k fixed per name
//   /events/<column>            (E) one dataset per column of EventRecord, written even
//                               when E = 0; counts int64, the rest float64
//   /frames/<k>                 k written in decimal without padding: sort numerically
//   /frames/<k>/fe/...          omitted when the frame has no FE element;
//   /frames/<k>/de/..., beams/  omitted when the frame has no DE; beams/ (0 rows) kept
//                               when it has DEs but no beam.
// Objects carry no HDF5 time stamps, so identical runs give byte-identical files.
#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/remesh/event_record.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fdem {

class StateArchive;
namespace h5 {
class File;
}

struct ResultsMeta {
  std::string version; // tool version
  std::string config;  // resolved case file, YAML text
  std::uint64_t seed = 0;
};

// One snapshot. FE arrays describe the active part only, compactly numbered:
// fe_elements index rows of fe_nodes.
struct FrameData {
  double time = 0.0;
  ElementType fe_type = ElementType::H8;
  MatX3d fe_nodes;                         // (n,3) reference coordinates
  MatX3d fe_displacement;                  // (n,3)
  MatXi fe_elements;                       // (e, 8 or 4)
  Eigen::VectorXd fe_max_principal_strain; // (e) max over the element's Gauss points
  MatX3d de_position;                      // (N,3) current centres
  Eigen::VectorXd de_radius;               // (N)
  MatX3d de_velocity;                      // (N,3)
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> de_rotation; // (N,4) w,x,y,z
  std::vector<std::uint8_t> de_coupled;  // (N) 1 where the DE is glued to an FE face
  MatX2i beam_pairs;                     // (M,2) into the frame's DE arrays
  std::vector<std::uint8_t> beam_broken; // (M)
  Eigen::VectorXd beam_axial_strain;     // (M) (l − l_μ)/l_μ, tension > 0
};

// One output time of the history. `reaction` holds one entry per boundary-condition
// name (the same names in every row, in the same order); `series` likewise, each a
// fixed-length vector.
struct HistoryRow {
  double time = 0.0;
  double energy_kinetic = 0.0;
  double energy_elastic = 0.0;
  double energy_dissipated = 0.0;
  double work_external = 0.0;
  std::vector<std::pair<std::string, Vec3>> reaction;
  std::vector<std::pair<std::string, std::vector<double>>> series;
};

// summary.json: the run's counts, energies, step sizes and wall times (docs/results_format.md).
// Values are written as JSON numbers, strings, arrays of numbers or nested objects of numbers.
struct Summary {
  std::vector<std::pair<std::string, double>> numbers;             // "n_fe_initial": 5600
  std::vector<std::pair<std::string, std::string>> strings;        // "case": "..."
  std::vector<std::pair<std::string, std::vector<double>>> arrays; // "substitution_times"
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, double>>>>
      objects; // "wall_time_s": {"total": ..., "packing": ...}
};

class ResultsWriter {
public:
  // Creates `out_dir` if needed; InputError if it cannot (message names the path).
  ResultsWriter(std::filesystem::path out_dir, ResultsMeta meta);
  ~ResultsWriter();
  ResultsWriter(const ResultsWriter&) = delete;
  ResultsWriter& operator=(const ResultsWriter&) = delete;

  // Times must increase strictly across frames; RuntimeError on a shape mismatch or an
  // index out of range (a bug in the caller); a refused frame is not written.
  void add_frame(const FrameData& frame);
  // Times must increase strictly; names and series lengths must match the first row
  // (names are dataset names: not empty, no '/', no repeats). RuntimeError otherwise.
  void add_history(HistoryRow row);
  // Times must not decrease (several substitutions may share a step); counts >= 0.
  void add_event(const EventRecord& event);
  Index num_frames() const;

  // Writes history and events, closes and renames results.h5, writes results.xdmf
  // (relative references to results.h5) and summary.json. Call once: afterwards every
  // call but num_frames() and directory() is a RuntimeError. A summary that
  // summary_json refuses leaves the writer as it was.
  void finish(const Summary& summary);

  const std::filesystem::path& directory() const;

  // ---- checkpoints (solver/run/checkpoint.hpp) ----
  // What the writer holds in memory (history, events, the frames' index), under `prefix`.
  void save_progress(StateArchive& archive, const std::string& prefix) const;
  // Copies the frames written so far into `destination` under `group` (/<group>/<k>).
  void copy_frames(h5::File& destination, const std::string& group) const;
  // A writer that continues a checkpointed one: a new .partial holding the frames copied
  // back from `frames` (under `group`), history and events from the archive. InputError if
  // the archive or the frames do not fit together.
  ResultsWriter(std::filesystem::path out_dir, ResultsMeta meta, const StateArchive& archive,
                const std::string& prefix, const h5::File& frames, const std::string& group);

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// JSON text of a summary (keys in the order given, numbers first, then strings,
// arrays, objects; numbers in shortest round-trip form; NaN and infinities as null).
// RuntimeError on a repeated key.
std::string summary_json(const Summary& summary);

} // namespace fdem
