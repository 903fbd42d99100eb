// Makes Debian 12's LAMMPS headers (liblammps-dev 20220106) compile.
//
// The headers include "fmt/format.h" and call fmt::make_args_checked() in the
// format-string overloads of Error and utils::logmesg; the library was built
// with its own copy of fmt (namespace fmt::v7_lmp) and ships none, and
// Debian's libfmt-dev (9.x) no longer has make_args_checked.  This header is
// force-included (CMake: -include) before every LAMMPS header of the LAMMPS
// build; it declares make_args_checked so the templates parse, and fails the
// build if one is used: the package's styles give LAMMPS plain-text messages
// through soilbag::warning/error_all/error_one (src_fix/lammps/engine_lammps.h),
// whose std::string overloads the library exports.  A LAMMPS source tree
// (docs/lammps.md) does not need this file.
#ifndef SOILBAG_DEBIAN_FMT_COMPAT_H
#define SOILBAG_DEBIAN_FMT_COMPAT_H

#include <fmt/format.h>

#if FMT_VERSION >= 90000
namespace fmt {
template <typename... Args, typename S>
format_args make_args_checked(const S &, const Args &...) {
  static_assert(sizeof(S) == 0,
                "soilbag: a LAMMPS format-string overload (Error::all/one/warning or utils::logmesg with a char "
                "pointer) is used; give the message as a std::string (soilbag::warning, error_all, error_one)");
  return {};
}
}  // namespace fmt
#endif

#endif
