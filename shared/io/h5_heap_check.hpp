#pragma once
// A structural check of an HDF5 file's global heap collections, run before the
// HDF5 library reads the file.
//
// Variable-length strings (the packing file's `version` and `config`
// attributes, the calibration cache's texts) live in global heap collections.
// HDF5 1.10 trusts the object sizes stored there: a corrupt size makes
// H5HG_read copy far past the collection (a crash, found by fuzzing
// read_packing), and a zero-sized free-space object makes the collection
// parser loop forever. So every collection in the file is walked here first,
// by the format specification (HDF5 File Format, "Global Heap"), as HDF5 1.10
// walks it when loading the collection.

#include <filesystem>

namespace fdem::h5 {

// Throws InputError "<file>: corrupt HDF5 global heap at byte <offset>: ..."
// when a collection's objects do not fit inside it. A collection is recognised
// by its signature "GCOL", version 1, zero reserved bytes and a size of at least
// 4 KiB that fits in the file (so that stray "GCOL" bytes in data are not
// mistaken for one).
void check_global_heaps(const std::filesystem::path& file);

} // namespace fdem::h5
