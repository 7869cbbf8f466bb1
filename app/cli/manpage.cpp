// sphx-manpage OUT.1: writes sphx(1) in troff from the CLI11 definitions that sphx itself parses with
// (buildApp), every subcommand and option with its help text, type and default. Run at build time.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "sphx/kernel.hpp"

namespace {

// troff: a backslash is \e, a leading dot or quote is escaped, a hyphen in an option is \-.
std::string esc(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '\\') o += "\\e";
    else if (c == '-') o += "\\-";
    else o += c;
  }
  if (!o.empty() && (o[0] == '.' || o[0] == '\'')) o = "\\&" + o;
  return o;
}

void options(std::ostream& os, const CLI::App& app) {
  for (const CLI::Option* opt : app.get_options()) {
    const std::string names = opt->get_name(false, true);
    if (names.empty() || names == "--help" || names == "-h,--help") continue;
    os << ".TP\n\\fB" << esc(names) << "\\fR";
    const std::string type = opt->get_type_name();
    if (!type.empty() && opt->get_type_size() != 0) os << " \\fI" << esc(type) << "\\fR";
    os << "\n" << esc(opt->get_description());
    if (!opt->get_default_str().empty()) os << " (default: " << esc(opt->get_default_str()) << ")";
    if (opt->get_required()) os << " (required)";
    os << "\n";
  }
}

void subcommands(std::ostream& os, const CLI::App& app, const std::string& path) {
  for (const CLI::App* sub : app.get_subcommands({})) {
    const std::string name = path + " " + sub->get_name();
    os << ".SS " << esc(name) << "\n" << esc(sub->get_description()) << "\n";
    options(os, *sub);
    subcommands(os, *sub, name);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: sphx-manpage OUT.1\n";
    return 2;
  }
  CLI::App app{sphx::cli::kDescription, "sphx"};
  sphx::cli::buildApp(app);
  std::ostringstream os;
  os << ".TH SPHX 1 \"\" \"sphx " << SPHX_VERSION << "\" \"User Commands\"\n"
     << ".SH NAME\nsphx \\- how well SPH approximates the pressure force, and how to choose h\n"
     << ".SH SYNOPSIS\n.B sphx\n.I subcommand\n[options]\n.br\n.B sphx \\-\\-version\n"
     << ".SH DESCRIPTION\n" << esc(app.get_description()) << "\n.PP\n"
     << "Every subcommand prints its own help with \\-\\-help. Real\\-valued options accept fractions "
        "(\\-\\-gamma 5/3). Exit status: 0 on success, 1 for a bad input file or an unwritable output, 2 for "
        "bad arguments or work refused because it cannot fit in memory.\n"
     << ".SH SUBCOMMANDS\n";
  subcommands(os, app, "sphx");
  os << ".SH KERNELS\nThe \\-\\-kernel option (and the key \"kernel\" of presets, sessions and study configs) "
        "takes one of: " << esc(sphx::kernelNames()) << ". m4 is the paper's cubic spline, eq. (2), with support 2h; "
        "m5 and m6 are the quartic and quintic B\\-splines with support 2.5h and 3h; the Wendland kernels have "
        "support 2h. N_n counts the neighbours inside the support. An unknown name exits 2 with this list.\n";
  os << ".SH ENVIRONMENT\n.TP\n.B SPHX_PRESETS\nA folder of preset .json files instead of the installed ones.\n"
     << ".TP\n.B SPHX_ISA\navx512, avx2 or sse2: the whole\\-field kernels to use instead of the best this "
        "processor runs.\n"
     << ".SH FILES\n.TP\n.I <prefix>/share/sphx/presets\nThe paper's figures as presets (fig1 … fig13), "
        "found relative to the installed binary.\n";
  std::ofstream out(argv[1], std::ios::binary);
  out << os.str();
  return out ? 0 : 1;
}
