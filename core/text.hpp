#pragma once
#include <string>
#include <string_view>

/// Numbers and text as liftopt prints them: one formatter for every report, message and label.
namespace liftopt::core {

/// "12.3" style fixed formatting with `digits` significant digits; "n/a" for NaN.
std::string format_number(double value, int digits = 4);

/// "12.3 ± 0.4" with the standard error, or "12.3" when the error is unknown.
std::string format_estimate(double mean, double stderr_value, int digits = 4);

/// A wall time as a report prints it, with its unit: seconds under a minute ("0.00876 s", "42.1 s"), minutes
/// from one minute on ("3.52 min"), `digits` significant digits; so a search that ran nothing is not "1.46e-04 min".
std::string format_duration(double seconds, int digits = 3);

/// A number as --set takes it, with 17 significant digits (round-trips exactly).
std::string number_literal(double value);

/// `digits` significant digits in the shorter of fixed and scientific notation, as printf's %g writes them
/// ("0.0001234", "1.5e+06", "nan"): what an ostream with precision(digits) writes, without the stream.
std::string format_general(double value, int digits);

/// A count and its noun, the singular for exactly one: counted(1, "run", "runs") is "1 run", counted(0, "run",
/// "runs") "0 runs". For printed counts, so a report never says "1 runs".
std::string counted(long long n, std::string_view singular, std::string_view plural);

/// A number in a data file (CSV, VTK): 9 significant digits, %g style, so a float reads back exactly.
std::string format_full(double value);

/// The offset of the first byte of `text` that does not belong to well-formed UTF-8 (overlong forms, surrogates
/// and code points beyond U+10FFFF count as malformed), or std::string::npos when it is all well formed.
/// JSON and the archive hold UTF-8 only, so such a name or label would fail only when the results are written.
std::size_t invalid_utf8_at(std::string_view text);

/// The terminal columns of UTF-8 `text`, one a code point ("±" and "°" are one column, two bytes): what a table
/// pads to, so that a column lines up under its header whatever its cells hold.
std::size_t display_columns(std::string_view text);

/// `text` for an error message: control characters and bytes outside well-formed UTF-8 as \xNN, so the
/// message stays on one line and prints on any terminal.
std::string printable(std::string_view text);

}  // namespace liftopt::core
