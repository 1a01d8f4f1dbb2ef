// What the API refuses (issue 17): every refused input returns an Error with its code and a
// message naming what is wrong, and changes nothing. Transfer functions however built, settings,
// hand-edited frames, image sizes, destroyed, foreign and orphaned handles.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "support.hpp"

using namespace bccray;

namespace {

// The error's code, and that its message contains `part`.
template <class R>
void checkRefused(const R& r, ErrorCode code, const std::string& part)
{
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.code() == code);
    CHECK(r.error().find(part) != std::string::npos);
    CHECK(r.error().find('\n') == std::string::npos);
}

Volume smallVolume(Grid grid)
{
    auto v = synthMarschnerLobb(grid, 12);
    REQUIRE_MESSAGE(v.ok(), v.error());
    return std::move(*v);
}

RenderSettings smallSettings(const Volume& vol, int w = 16, int h = 12)
{
    RenderSettings rs;
    rs.width = w;
    rs.height = h;
    rs.camera = orbitCamera(vol, OrbitView{});
    return rs;
}

TransferFunction ramp()
{
    TransferFunction tf;
    tf.points = {{0.0, {0.0, 0.0, 0.0, 0.0}}, {1.0, {1.0, 0.5, 0.25, 0.5}}};
    return tf;
}

} // namespace

TEST_CASE("transfer functions built in code are validated: finite, in range, increasing, non-empty")
{
    const Volume vol = smallVolume(Grid::CC);
    const RenderSettings rs = smallSettings(vol);
    struct Bad
    {
        const char* what;
        TransferFunction tf;
        std::string message;
    };
    std::vector<Bad> bad;
    bad.push_back({"empty", TransferFunction{}, "transfer function has no points"});
    TransferFunction t = ramp();
    t.points[1].rgba.a = 1.5; // filled a third of the table with NaN before issue 17
    bad.push_back({"opacity 1.5", t, "transfer function point 1: colour and opacity must lie in [0, 1]"});
    t = ramp();
    t.points[0].rgba.r = -0.1;
    bad.push_back({"negative colour", t, "transfer function point 0: colour and opacity must lie in [0, 1]"});
    t = ramp();
    t.points[1].rgba.g = std::nan("");
    bad.push_back({"NaN colour", t, "transfer function point 1: element 2 is not finite"});
    t = ramp();
    t.points[0].value = std::numeric_limits<double>::infinity();
    bad.push_back({"infinite value", t, "transfer function point 0: element 0 is not finite"});
    t = ramp();
    t.points[1].value = 1e31;
    bad.push_back({"huge value", t, "transfer function point 1: value must lie within +-1e30"});
    t = ramp();
    t.points[1].value = -1.0;
    bad.push_back({"decreasing", t, "transfer function point 1: values must be non-decreasing"});
    t = ramp();
    t.points[1].value = 1e-25;
    bad.push_back({"too narrow", t, "too narrow for a single-precision table"});
    for (const Bad& b : bad) {
        CAPTURE(b.what);
        checkRefused(b.tf.validate(), ErrorCode::invalid_argument, b.message);
        checkRefused(prepareFrame(vol, b.tf, rs, Scheme::CCTrilinear), ErrorCode::invalid_argument, b.message);
    }
    // A file that cannot be read is an io_error; its contents, an invalid_argument.
    checkRefused(TransferFunction::load("/nonexistent/tf.json"), ErrorCode::io_error,
                 "cannot open transfer function '/nonexistent/tf.json'");
    checkRefused(TransferFunction::fromJson("[[0, 0, 0, 0, 2]]"), ErrorCode::invalid_argument,
                 "transfer function point 0: colour and opacity must lie in [0, 1]");
    CHECK(ramp().validate().ok());
    CHECK(TransferFunction::defaultPreset().validate().ok());
    // A step (two points at one value) is allowed.
    t = ramp();
    t.points[1].value = 0.0;
    CHECK(t.validate().ok());
}

TEST_CASE("settings outside their ranges are refused")
{
    const Volume vol = smallVolume(Grid::CC);
    const TransferFunction tf = ramp();
    struct Bad
    {
        const char* what;
        RenderSettings s;
        std::string message;
    };
    std::vector<Bad> bad;
    auto with = [&](const char* what, auto change, const std::string& message) {
        RenderSettings s = smallSettings(vol);
        change(s);
        bad.push_back({what, s, message});
    };
    with("step 0", [](RenderSettings& s) { s.step = 0.0; }, "step must lie between");
    with("step NaN", [](RenderSettings& s) { s.step = std::nan(""); }, "step must lie between");
    with("width 0", [](RenderSettings& s) { s.width = 0; }, "image size must be between");
    with("height -3", [](RenderSettings& s) { s.height = -3; }, "image size must be between");
    with("width 20000", [](RenderSettings& s) { s.width = 20000; }, "image size must be between");
    with("too many pixels", [](RenderSettings& s) { s.width = s.height = 16384; }, "exceeds the limit of 2^26");
    with("mode 7", [](RenderSettings& s) { s.mode = RenderMode(7); }, "unknown render mode");
    with("max steps 0", [](RenderSettings& s) { s.maxSteps = 0; }, "maximum step count must be positive");
    with("ert 0", [](RenderSettings& s) { s.ert = 0.0; }, "ert must be a positive number");
    with("fov 180", [](RenderSettings& s) { s.camera.fovDeg = 180.0; }, "field of view");
    for (const Bad& b : bad) {
        CAPTURE(b.what);
        checkRefused(prepareFrame(vol, tf, b.s, Scheme::CCTrilinear), ErrorCode::invalid_argument, b.message);
    }
    // A scheme of the other grid.
    checkRefused(prepareFrame(vol, tf, smallSettings(vol), Scheme::BCCSheared), ErrorCode::invalid_argument,
                 "needs a bcc volume");
}

// Whether code outside the library could reach a frame's parameter block or rewrite its scheme.
template <class F>
concept ExposesParams = requires(F f) { f.params; } || requires(F f) { f.params_; } ||
                        requires(F f) { f.scheme = Scheme::BCCSheared; } || requires(F f) { f.scheme_; };

TEST_CASE("a frame keeps its parameter block and scheme to itself and answers queries about them")
{
    static_assert(!ExposesParams<Frame>);
    static_assert(!ExposesParams<ProbeFrame>);
    const Volume vol = smallVolume(Grid::BCC);
    RenderSettings s = smallSettings(vol);
    s.width = 20;
    s.height = 14;
    s.mode = RenderMode::ISO;
    s.shading.enabled = true;
    s.shading.gradients = Gradients::Lattice;
    auto frame = prepareFrame(vol, ramp(), s, Scheme::BCCSheared);
    REQUIRE_MESSAGE(frame.ok(), frame.error());
    CHECK(frame->scheme() == Scheme::BCCSheared);
    CHECK(frame->width() == 20);
    CHECK(frame->height() == 14);
    CHECK(frame->mode() == RenderMode::ISO);
    CHECK(frame->latticeGradients());
    s.mode = RenderMode::MIP; // nothing to shade
    auto mip = prepareFrame(vol, ramp(), s, Scheme::BCCSheared);
    REQUIRE(mip.ok());
    CHECK(mip->mode() == RenderMode::MIP);
    CHECK(!mip->latticeGradients());
    CHECK(frame->skipping() == (frame->macrocells() != glm::ivec3(0)));
    CHECK(frame->skipping() == !frame->cells.empty());
    const ShearFrame shear{1, -1, 1};
    const ProbeFrame at = probeFrame(vol, shear);
    CHECK(at.shear().axis == 1);
    CHECK(at.shear().signB == -1);
    CHECK(at.shear().signC == 1);
}

TEST_CASE("the renderer refuses hand-edited frames, stale handles and orphaned frames, and records nothing")
{
    VulkanSession* vk = test::vulkan();
    if (!vk)
        return;
    Renderer& r = *vk->renderer;
    const Volume cc = smallVolume(Grid::CC);
    const Volume bcc = smallVolume(Grid::BCC);
    auto frame = prepareFrame(cc, ramp(), smallSettings(cc), Scheme::CCTrilinear);
    REQUIRE(frame.ok());
    auto bccFrame = prepareFrame(bcc, ramp(), smallSettings(bcc), Scheme::BCCSheared);
    REQUIRE(bccFrame.ok());
    auto gv = r.createVolume(cc, {.queue = vk->context->queue()});
    REQUIRE(gv.ok());
    auto gf = r.createFrame(*gv, *frame);
    REQUIRE(gf.ok());
    const RendererStats before = r.stats();

    // The frame knows its scheme and its volume.
    CHECK(r.frameInfo(*gf)->scheme == Scheme::CCTrilinear);
    CHECK(r.frameInfo(*gf)->volume == *gv);
    CHECK(r.volumeInfo(*gv)->lattice.grid == Grid::CC);

    SUBCASE("frames the renderer cannot render")
    {
        Frame f = *frame;
        detail::FrameAccess::setScheme(f, Scheme(99));
        checkRefused(r.createFrame(*gv, f), ErrorCode::invalid_argument, "unknown scheme 99");
        checkRefused(r.updateFrame(*gf, f), ErrorCode::invalid_argument, "unknown scheme 99");
        checkRefused(r.createFrame(*gv, *bccFrame), ErrorCode::invalid_argument,
                     "scheme sheared is for the bcc grid, the volume is cc");
        checkRefused(r.updateFrame(*gf, *bccFrame), ErrorCode::invalid_argument, "is for the bcc grid");
        f = *frame;
        f.tf.entries[5].a = std::nanf("");
        checkRefused(r.createFrame(*gv, f), ErrorCode::invalid_argument, "transfer-function table entry 5");
        checkRefused(r.updateFrame(*gf, f), ErrorCode::invalid_argument, "transfer-function table entry 5");
        f = *frame;
        f.tf.entries.clear();
        checkRefused(r.createFrame(*gv, f), ErrorCode::invalid_argument, "no transfer-function table");
        f = *frame;
        detail::paramsOf(f).image.x = 0;
        checkRefused(r.createFrame(*gv, f), ErrorCode::invalid_argument, "image of 0x12 pixels");
        checkRefused(r.updateFrame(*gf, f), ErrorCode::invalid_argument, "create a new frame for a new image size");
        checkRefused(r.setTarget(*gf, RenderTarget::image(VK_NULL_HANDLE, VK_FORMAT_R8G8B8A8_UNORM, 16, 12)),
                     ErrorCode::invalid_argument, "the target image view is null");
        checkRefused(r.renderMilliseconds(*gf), ErrorCode::invalid_argument, "no timestamp queries");
        CHECK(r.stats().allocations == before.allocations);
        CHECK(r.stats().ownedHandles == before.ownedHandles);
    }
    SUBCASE("destroyed, foreign and orphaned handles")
    {
        // A frame whose volume was destroyed records nothing until it gets another.
        r.destroyVolume(*gv);
        r.destroyVolume(*gv); // harmless
        checkRefused(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }),
                     ErrorCode::invalid_argument, "the frame's volume was destroyed");
        checkRefused(r.updateFrame(*gf, *frame), ErrorCode::invalid_argument, "the frame's volume was destroyed");
        CHECK_FALSE(r.frameInfo(*gf)->volumeAlive);
        checkRefused(r.volumeInfo(*gv), ErrorCode::invalid_argument, "not this renderer's, or was destroyed");
        checkRefused(r.createFrame(*gv, *frame), ErrorCode::invalid_argument, "not this renderer's, or was destroyed");
        auto other = r.createVolume(cc, {.queue = vk->context->queue()});
        REQUIRE(other.ok());
        REQUIRE(r.updateFrame(*gf, *other, *frame).ok());
        checkRefused(r.recordRender(VK_NULL_HANDLE, *gf), ErrorCode::invalid_argument, "needs a command buffer");
        REQUIRE(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }).ok());
        auto out = r.readback(*gf);
        REQUIRE(out.ok());
        CHECK(test::compareImages(renderCpu(cc, *frame), *out).maxFloat == 0.0f);
        // A destroyed frame: every call refuses it.
        r.destroyFrame(*gf);
        r.destroyFrame(*gf);
        checkRefused(vk->submitter->run([&](VkCommandBuffer cmd) { return r.recordRender(cmd, *gf); }),
                     ErrorCode::invalid_argument, "the frame is not this renderer's, or was destroyed");
        checkRefused(r.updateFrame(*gf, *frame), ErrorCode::invalid_argument, "the frame is not this renderer's");
        checkRefused(r.setTarget(*gf, {}), ErrorCode::invalid_argument, "the frame is not this renderer's");
        checkRefused(r.readback(*gf), ErrorCode::invalid_argument, "the frame is not this renderer's");
        checkRefused(r.frameInfo(*gf), ErrorCode::invalid_argument, "the frame is not this renderer's");
        checkRefused(r.recordRender(VK_NULL_HANDLE, GpuFrame{}), ErrorCode::invalid_argument, "the frame is not");
        // Another renderer's handles.
        DeviceHandles h{vk->context->instance(), vk->context->physicalDevice(), vk->context->device(),
                        vk->context->queueFamily()};
        auto second = Renderer::create(h);
        REQUIRE(second.ok());
        auto foreign = (*second)->createFrame(*other, *frame);
        checkRefused(foreign, ErrorCode::invalid_argument, "the volume is not this renderer's");
        // Probes: more points than the batch holds.
        auto probe = r.createProbe(*other, probeFrame(cc, frame->shear), Scheme::CCTrilinear, 2);
        REQUIRE(probe.ok());
        const std::vector<glm::vec3> three(3, glm::vec3(0.0f));
        checkRefused(r.setProbePoints(*probe, three), ErrorCode::invalid_argument, "exceed the probe's capacity of 2");
        checkRefused(r.createProbe(*other, probeFrame(cc, frame->shear), Scheme::CCTrilinear, 0),
                     ErrorCode::invalid_argument, "probe batch of 0 points");
        r.destroyProbe(*probe);
        checkRefused(r.probeValues(*probe), ErrorCode::invalid_argument, "the probe is not this renderer's");
        r.destroyVolume(*other);
    }
    r.destroyFrame(*gf);
    r.destroyVolume(*gv);
    CHECK(test::liveObjects(r) == 0);
    CHECK(r.stats().ownedHandles == 0);
    CHECK(r.stats().allocations == 0);
    CHECK(r.stats().deviceBytes == 0);
    test::checkValidationClean();
}
