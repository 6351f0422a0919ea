#pragma once
// Export of one channel of an LCM log to CSV, every event through the guarded decode path (bus::guardedDecode).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "cocarry/processes/logger/log_reader.hpp"

namespace cocarry::logger {

struct ExportOptions {
  std::string log_path;
  std::string channel;
  std::string csv_path;  // empty: no CSV (npy_path then must be set)
  std::string type;      // empty: from the channel's suffix, else from the first event's type hash
  // The same table (every CSV column, log_utime_us first) as NumPy's .npy: a structured array of one float64 field
  // per column, named as the CSV's header (np.load(f)["q_0"]); the exact values of the CSV's fields, which
  // tools/plots/csvload.py loads ~10x faster than the text. Empty: none.
  std::string npy_path;
  LogReaderLimits limits;
};

struct ExportResult {
  std::string type;                         // message type used
  int64_t rows = 0;                         // events decoded, validated and written
  int64_t rejected = 0;                     // events on the channel that failed the guarded path
  std::map<std::string, int64_t> reasons;   // rejection reason -> count
  int64_t corrupt_records = 0;              // log records skipped as corrupt
  std::map<std::string, int64_t> channels;  // every channel in the log -> events
};

/// Names of the types export understands (the fixed-layout cocarry messages).
std::vector<std::string> exportableTypes();
/// The type for a channel name by its suffix (STATE -> robot_state_t, ...); empty if none matches.
std::string typeForChannel(const std::string& channel);
/// The type whose LCM hash starts this buffer; empty if none.
std::string typeForHash(const uint8_t* data, size_t size);
/// CSV header: log_utime_us, then the type's fields (arrays as name_0..name_n). Throws InputError for unknown types.
std::string csvHeader(const std::string& type);

/// Throws cocarry::InputError for a missing log, an unknown type, a channel absent from the log (listing those
/// present), or an unwritable CSV. Bad events are counted in the result, never fatal.
ExportResult exportCsv(const ExportOptions& opt);
/// Several channels of one log (every option's log_path the same), each to its CSV, in one pass over the log; the
/// same rules and errors as exportCsv, results in the options' order.
std::vector<ExportResult> exportCsvs(const std::vector<ExportOptions>& opts);

/// A table that exportCsvs wrote as .npy: column names and the values row by row.
struct NpyTable {
  std::vector<std::string> columns;
  int64_t rows = 0;
  std::vector<double> values;  // rows x columns, row-major
  /// Index of a column; throws InputError naming the file if absent.
  size_t column(const std::string& name) const;
  std::string path;
};
/// Reads an export's .npy (format 1.0, a structured array of '<f8' fields). Throws InputError for a missing file,
/// another layout or a truncated body.
NpyTable readNpyTable(const std::string& path);

}  // namespace cocarry::logger
