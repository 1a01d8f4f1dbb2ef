#include "support.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numbers>
#include <mutex>

#include <doctest/doctest.h>

#include "image.hpp"

namespace bccray::test {

namespace {

std::unique_ptr<VulkanSession> g_session;
std::string g_error;
std::size_t g_seen = 0;
std::once_flag g_once;

// A size header in front of each allocation (realloc must know the old size); alignments up to
// its size are kept.
constexpr std::size_t kHeader = 64;

void* VKAPI_PTR countAlloc(void* user, std::size_t size, std::size_t align, VkSystemAllocationScope)
{
    if (align > kHeader)
        return nullptr;
    auto* base = static_cast<unsigned char*>(std::aligned_alloc(kHeader, kHeader + (size + kHeader - 1) / kHeader * kHeader));
    if (!base)
        return nullptr;
    std::memcpy(base, &size, sizeof(size));
    auto* c = static_cast<CountingAllocator*>(user);
    ++c->live;
    ++c->total;
    c->bytes += long(size);
    return base + kHeader;
}

void VKAPI_PTR countFree(void* user, void* p)
{
    if (!p)
        return;
    auto* base = static_cast<unsigned char*>(p) - kHeader;
    std::size_t size = 0;
    std::memcpy(&size, base, sizeof(size));
    auto* c = static_cast<CountingAllocator*>(user);
    --c->live;
    c->bytes -= long(size);
    std::free(base);
}

void* VKAPI_PTR countRealloc(void* user, void* old, std::size_t size, std::size_t align, VkSystemAllocationScope scope)
{
    if (!old)
        return countAlloc(user, size, align, scope);
    if (size == 0) {
        countFree(user, old);
        return nullptr;
    }
    void* p = countAlloc(user, size, align, scope);
    if (!p)
        return nullptr;
    std::size_t oldSize = 0;
    std::memcpy(&oldSize, static_cast<unsigned char*>(old) - kHeader, sizeof(oldSize));
    std::memcpy(p, old, oldSize < size ? oldSize : size);
    countFree(user, old);
    return p;
}

} // namespace

VkAllocationCallbacks CountingAllocator::callbacks()
{
    VkAllocationCallbacks cb{};
    cb.pUserData = this;
    cb.pfnAllocation = &countAlloc;
    cb.pfnReallocation = &countRealloc;
    cb.pfnFree = &countFree;
    return cb;
}

VulkanSession* vulkan()
{
    std::call_once(g_once, [] {
        ContextOptions o;
        o.validation = true;
        o.synchronizationValidation = true;
        auto s = VulkanSession::open(o);
        if (s)
            g_session = std::make_unique<VulkanSession>(std::move(*s));
        else
            g_error = s.error();
    });
    if (!g_session) {
        const char* req = std::getenv("BCCRAY_REQUIRE_VULKAN");
        if (req && std::string(req) == "1")
            FAIL("Vulkan device required (BCCRAY_REQUIRE_VULKAN=1) but unavailable: " << g_error);
        std::fprintf(stderr, "SKIPPED (no Vulkan device: %s)\n", g_error.c_str());
        MESSAGE("SKIPPED: no Vulkan device: " << g_error);
    }
    return g_session.get();
}

void checkValidationClean()
{
    if (!g_session)
        return;
    const auto msgs = g_session->context->validationMessages();
    for (std::size_t i = g_seen; i < msgs.size(); ++i)
        ADD_FAIL_CHECK_AT(__FILE__, __LINE__, "validation layer: " << msgs[i]);
    g_seen = msgs.size();
}

std::vector<std::string> takeValidationMessages()
{
    if (!g_session)
        return {};
    const auto msgs = g_session->context->validationMessages();
    std::vector<std::string> fresh(msgs.begin() + std::ptrdiff_t(g_seen), msgs.end());
    g_seen = msgs.size();
    return fresh;
}

ImageDiff compareImages(const RenderOutput& a, const RenderOutput& b)
{
    ImageDiff d;
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    const auto a8 = toRgba8(a.pixels), b8 = toRgba8(b.pixels);
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        bool differs = false;
        for (int c = 0; c < 4; ++c) {
            const float x = a.pixels[i][c], y = b.pixels[i][c];
            // A NaN on one side (or two NaNs of different bits) is the largest difference there is.
            const float fd = std::abs(x - y);
            d.maxFloat = fd == fd ? std::max(d.maxFloat, fd)
                                : (std::bit_cast<std::uint32_t>(x) == std::bit_cast<std::uint32_t>(y) ? d.maxFloat : INFINITY);
            const int e = std::abs(int(a8[4 * i + std::size_t(c)]) - int(b8[4 * i + std::size_t(c)]));
            d.max8 = std::max(d.max8, e);
            differs = differs || e != 0;
        }
        if (differs) {
            if (d.pixels8 == 0) {
                d.firstX = int(i % std::size_t(a.width));
                d.firstY = int(i / std::size_t(a.width));
            }
            ++d.pixels8;
        }
        if (a.samples[i] != b.samples[i] || (!a.leapt.empty() && !b.leapt.empty() && a.leapt[i] != b.leapt[i]))
            d.samplesEqual = false;
    }
    return d;
}

std::string writeDiffImage(const std::string& name, const RenderOutput& a, const RenderOutput& b)
{
    const int w = a.width, h = a.height;
    std::vector<glm::vec4> px(std::size_t(3 * w) * std::size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t s = std::size_t(y) * std::size_t(w) + std::size_t(x);
            const std::size_t row = std::size_t(y) * std::size_t(3 * w);
            px[row + std::size_t(x)] = a.pixels[s];
            px[row + std::size_t(w + x)] = b.pixels[s];
            px[row + std::size_t(2 * w + x)] = glm::vec4(16.0f * glm::abs(glm::vec3(a.pixels[s] - b.pixels[s])), 1.0f);
        }
    const std::string path = std::string(BCCRAY_TEST_OUTPUT_DIR) + "/" + name + "_diff.png";
    (void)savePng(path, 3 * w, h, toRgba8(px));
    return path;
}


// d/dp of marschnerLobb (volume.cpp): f = (1 - sin(pi z/2) + alpha (1 + rho(r))) / (2 (1 + alpha)),
// rho(r) = cos(2 pi fM cos(pi r/2)), r = |(x, y)|.
TransferFunction rampFor(const Volume& v)
{
    const double lo = v.minValue, hi = v.maxValue;
    TransferFunction tf;
    tf.points = {{lo, {0.1, 0.2, 0.8, 0.0}},
                 {lo + 0.45 * (hi - lo), {0.9, 0.6, 0.2, 0.05}},
                 {lo + 0.6 * (hi - lo), {1.0, 0.9, 0.7, 0.4}},
                 {hi, {1.0, 1.0, 1.0, 0.8}}};
    REQUIRE(tf.validate().ok());
    return tf;
}

glm::dvec3 mlGradient(glm::dvec3 p)
{
    constexpr double alpha = 0.25, fM = 6.0;
    const double norm = 1.0 / (2.0 * (1.0 + alpha));
    const double r = std::sqrt(p.x * p.x + p.y * p.y);
    // drho/dr = sin(2 pi fM cos(pi r/2)) * 2 pi fM * sin(pi r/2) * pi/2
    const double drho = std::sin(2.0 * std::numbers::pi * fM * std::cos(std::numbers::pi * r / 2.0)) * std::numbers::pi * std::numbers::pi * fM * std::sin(std::numbers::pi * r / 2.0);
    const double gr = r > 0.0 ? alpha * drho * norm / r : 0.0;
    return glm::dvec3(gr * p.x, gr * p.y, -(std::numbers::pi / 2.0) * std::cos(std::numbers::pi * p.z / 2.0) * norm);
}

AngleStats angleStats(std::vector<double> deg)
{
    std::sort(deg.begin(), deg.end());
    AngleStats s;
    for (double d : deg)
        s.mean += d;
    s.mean /= double(deg.size());
    s.p95 = deg[std::size_t(0.95 * double(deg.size() - 1))];
    return s;
}

double Lcg::uniform01()
{
    state = state * 1664525u + 1013904223u;
    return double(state >> 8) / double(1u << 24);
}

} // namespace bccray::test
