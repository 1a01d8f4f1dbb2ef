// frame_access.hpp - the library's own access to what a Frame and a ProbeFrame keep private: the
// shader parameter block (shaders/shared/params.h) and the scheme a frame was prepared for. Not
// installed: the backends, the distributed path, the command and the tests include it.
#pragma once

#include <bccray/render_setup.hpp>

namespace bccray::detail {

struct FrameAccess
{
    static const sh::RenderParams& params(const Frame& f) noexcept { return f.params_; }
    static sh::RenderParams& params(Frame& f) noexcept { return f.params_; }
    static void setScheme(Frame& f, Scheme s) noexcept { f.scheme_ = s; }
    static const sh::RenderParams& params(const ProbeFrame& p) noexcept { return p.params_; }
    static sh::RenderParams& params(ProbeFrame& p) noexcept { return p.params_; }
};

template <class F>
decltype(auto) paramsOf(F& frame) noexcept
{
    return FrameAccess::params(frame);
}

} // namespace bccray::detail
