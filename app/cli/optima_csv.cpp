#include "optima_csv.hpp"

#include "csv.hpp"

namespace sphx::cli {

namespace {
void writeOptimum(std::ostream& os, const Optimum& o) {
  os << ',' << formatNumber(o.h) << ',' << o.nNgb;
  for (const double v : {o.errors.eR, o.errors.eMod, o.errors.eDir, o.errors.cosTheta}) os << ',' << formatNumber(v);
  os << ',' << optimumFlagNames(o.flags);
}
}  // namespace

std::string optimaHeader(KernelColumn kernel) {
  return std::string("id,shell,r,r_over_rc,h_Er,n_ngb_Er,E_r_at_Er,E_mod_at_Er,E_dir_at_Er,cos_theta_at_Er,flags_Er,"
                     "h_Emod,n_ngb_Emod,E_r_at_Emod,E_mod_at_Emod,E_dir_at_Emod,cos_theta_at_Emod,flags_Emod,"
                     "nn_window,emod_choice,") +
         (kernel == KernelColumn::Write ? "kernel," : "") +
         "h_Er_global,n_ngb_Er_global,E_r_at_Er_global,h_Emod_global,n_ngb_Emod_global,crossings";
}

void writeOptimaRow(std::ostream& os, Study& study, std::size_t q, KernelColumn kernel) {
  const ProbeOptima& po = study.optima()[q];
  const ProbeSet& probes = study.probes();
  const StudyParams& p = study.params();
  const double r = study.particles().positions().col(probes.ids[q]).norm();
  os << probes.ids[q] << ',' << probes.shell[q] << ',' << formatNumber(r) << ',' << formatNumber(r / p.rc);
  writeOptimum(os, po.byEr);
  writeOptimum(os, po.byEmod);
  os << ',' << windowText(p.optimum.window) << ',' << modulusChoiceName(p.optimum.modulus) << ',';
  if (kernel == KernelColumn::Write) os << kernelName(p.kernel) << ',';
  os << formatNumber(po.globalEr.h) << ',' << po.globalEr.nNgb << ',' << formatNumber(po.globalEr.errors.eR) << ','
     << formatNumber(po.globalEmod.h) << ',' << po.globalEmod.nNgb << ',' << po.crossings.size();
}

}  // namespace sphx::cli
