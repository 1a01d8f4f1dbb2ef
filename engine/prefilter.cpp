#include "prefilter.hpp"

#include "resample.hpp"

namespace bccray {

Result<Volume> prefilterFor(const Volume& vol, Scheme scheme, int threads)
{
    if (!schemeNeedsPrefilter(scheme))
        return vol;
    if (vol.lattice.grid != schemeGrid(scheme))
        return fail("scheme " + std::string(interpName(scheme)) + " is for grid " +
                    std::string(gridName(schemeGrid(scheme))) + ", the volume is " +
                    std::string(gridName(vol.lattice.grid)));
    return bsplineCoefficientVolume(vol, threads);
}

} // namespace bccray
