// `bccray view`: a window that renders through the library's public API (Renderer, frames with a
// storage-image target) with the command's own Vulkan context and a swapchain (presenter.hpp).
//
// Each loop: events (the window's, or the script's), then, if the view needs a new image, a
// frame: the next slot's fence, its renderer frame updated to the current scene, render, blit,
// panel, present. While the camera or the scene changes the render is reduced (a fraction of the
// window's size, scaled up by the blit) so that interaction keeps its frame rate; once the view
// has been at rest for kRestMs it is rendered once more at full quality, which is exactly the
// image `bccray render` makes of the same scene.
#include "view_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include <vulkan/vulkan.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "common_options.hpp"
#include "context.hpp"
#include "image.hpp"
#include "panel.hpp"
#include "presenter.hpp"
#include "macrocells.hpp"
#include "renderer.hpp"
#include "scene.hpp"
#include "script.hpp"
#include "view_model.hpp"

namespace bccray::cli {

namespace {

using view::ViewModel;
using Clock = std::chrono::steady_clock;

constexpr double kRestMs = 250.0;        // no change for this long: at rest, refine
constexpr double kInteractiveMs = 60.0;  // the render time that reduced frames aim at
constexpr int kMaxReduction = 6;

struct ViewOptions
{
    RenderOptions render;
    std::string script, screenshot;
    int frames = 0;
    bool noPanel = false;
};

double msBetween(Clock::time_point a, Clock::time_point b)
{
    return std::chrono::duration<double, std::milli>(b - a).count();
}

// GLFW reports errors through a callback: the last one, for the one-line message.
std::string& glfwMessage()
{
    static std::string m;
    return m;
}

struct GlfwSession
{
    bool ok = false;
    GLFWwindow* window = nullptr;
    ~GlfwSession()
    {
        if (window)
            glfwDestroyWindow(window);
        if (ok)
            glfwTerminate();
    }
};

// The pointer and keys, from the window or the script.
struct Input
{
    ViewModel* model = nullptr;
    view::Panel* panel = nullptr;
    bool down[3] = {false, false, false}; // left, right, middle
    double x = 0.0, y = 0.0;
    Camera camera; // the current view's camera (panning moves it)
    int height = 1;
    bool resized = false;
    bool event = false; // something happened: the panel may need a new frame

    void button(int b, bool press, bool fromWindow)
    {
        event = true;
        if (b < 0 || b > 2)
            return;
        if (press && fromWindow && panel && panel->wantsMouse())
            return;
        down[b] = press;
    }
    void move(double nx, double ny)
    {
        event = true;
        const double dx = nx - x, dy = ny - y;
        x = nx;
        y = ny;
        if (down[0])
            model->orbit(dx, dy);
        else if (down[1] || down[2])
            model->pan(dx, dy, height, camera);
    }
    void scroll(double notches, bool fromWindow)
    {
        event = true;
        if (fromWindow && panel && panel->wantsMouse())
            return;
        model->zoom(notches);
    }
    void key(const std::string& name, bool fromWindow)
    {
        event = true;
        if (fromWindow && panel && panel->wantsKeyboard())
            return;
        if (name == "r")
            model->resetView();
        else if (name == "h")
            model->panelVisible = !model->panelVisible;
        else if (name == "q" || name == "escape")
            model->closeRequested = true;
    }
};

Input* inputOf(GLFWwindow* w)
{
    return static_cast<Input*>(glfwGetWindowUserPointer(w));
}

void installCallbacks(GLFWwindow* window)
{
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        const int b = button == GLFW_MOUSE_BUTTON_LEFT ? 0 : button == GLFW_MOUSE_BUTTON_RIGHT ? 1 : button == GLFW_MOUSE_BUTTON_MIDDLE ? 2 : -1;
        inputOf(w)->button(b, action == GLFW_PRESS, true);
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) { inputOf(w)->move(x, y); });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) { inputOf(w)->scroll(dy, true); });
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        if (action != GLFW_PRESS)
            return;
        const char* name = key == GLFW_KEY_R ? "r" : key == GLFW_KEY_H ? "h" : key == GLFW_KEY_Q ? "q" : key == GLFW_KEY_ESCAPE ? "escape" : nullptr;
        if (name)
            inputOf(w)->key(name, true);
    });
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) { inputOf(w)->resized = true; });
    glfwSetWindowRefreshCallback(window, [](GLFWwindow* w) { inputOf(w)->event = true; });
}

// Plays the script's events against the input, one after another.
class ScriptPlayer
{
public:
    explicit ScriptPlayer(std::vector<view::ScriptEvent> events) : events_(events.begin(), events.end()) {}
    bool active() const { return !events_.empty(); }

    // Advances; returns an event for the loop to carry out (screenshot, save, resize), if any.
    std::optional<view::ScriptEvent> step(Input& in, GLFWwindow* window)
    {
        using K = view::ScriptEvent::Kind;
        while (active()) {
            view::ScriptEvent& e = events_.front();
            const auto now = Clock::now();
            if (!started_) {
                started_ = true;
                t0_ = now;
                if (e.kind == K::Drag) {
                    in.move(e.x0, e.y0);
                    in.button(e.button, true, false);
                }
            }
            const double t = msBetween(t0_, now);
            switch (e.kind) {
            case K::Wait:
                if (t < e.ms)
                    return std::nullopt;
                break;
            case K::Drag: {
                const double f = e.ms > 0.0 ? std::min(1.0, t / e.ms) : 1.0;
                in.move(e.x0 + f * (e.x1 - e.x0), e.y0 + f * (e.y1 - e.y0));
                if (f < 1.0)
                    return std::nullopt;
                in.button(e.button, false, false);
                break;
            }
            case K::Scroll: in.scroll(e.amount, false); break;
            case K::Key: in.key(e.text, false); break;
            case K::Resize: glfwSetWindowSize(window, e.width, e.height); break;
            case K::Close: glfwSetWindowShouldClose(window, GLFW_TRUE); break;
            case K::Screenshot:
            case K::SaveScene:
            case K::Scene: {
                view::ScriptEvent out = e;
                pop();
                return out;
            }
            }
            pop();
        }
        return std::nullopt;
    }

private:
    void pop()
    {
        events_.pop_front();
        started_ = false;
    }
    std::deque<view::ScriptEvent> events_;
    bool started_ = false;
    Clock::time_point t0_;
};

Result<void> saveScene(const ViewModel& m, const std::string& path)
{
    const RenderOptions o = m.scene();
    auto tf = TransferFunction::fromJson(o.tf);
    if (!tf)
        return tf.failure();
    auto j = sceneJson(o, *tf);
    if (!j)
        return j.failure();
    std::string text;
    try {
        text = j->dump(2) + "\n";
    } catch (const nlohmann::json::type_error&) {
        return fail("a path in the scene is not valid UTF-8, which a JSON scene file cannot hold");
    }
    return saveText(path, text);
}

std::string describe(const Volume& v, Scheme s)
{
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s %dx%dx%d %s, %s", gridName(v.lattice.grid).data(), v.lattice.dims.x,
                  v.lattice.dims.y, v.lattice.dims.z, voxelTypeName(v.type()).data(), interpName(s).data());
    return buf;
}

// The viewer proper; everything it made is released when it returns.
int runWindow(const ViewOptions& vo, const RenderOptions& o, RenderJob job, std::vector<view::ScriptEvent> events,
              const std::shared_ptr<std::vector<std::string>>& log)
{
    GlfwSession glfw;
    glfwSetErrorCallback([](int, const char* message) { glfwMessage() = message ? message : "unknown GLFW error"; });
    if (!glfwInit())
        return error(kExitFailure, "view needs a display (" + glfwMessage() + ")");
    glfw.ok = true;
    if (!glfwVulkanSupported())
        return error(kExitFailure, "view: GLFW finds no Vulkan loader or no surface extension for this display");
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    glfw.window = glfwCreateWindow(job.settings.width, job.settings.height, "bccray view", nullptr, nullptr);
    if (!glfw.window)
        return error(kExitFailure, "view cannot open a window (" + glfwMessage() + ")");
    GLFWwindow* window = glfw.window;

    std::uint32_t extCount = 0;
    const char** exts = glfwGetRequiredInstanceExtensions(&extCount);
    ContextOptions co;
    co.validation = o.backend.validate;
    co.device = o.backend.device;
    co.messageLog = log;
    for (std::uint32_t i = 0; i < extCount; ++i)
        co.instanceExtensions.emplace_back(exts[i]);
    co.createSurface = [window](VkInstance instance, VkSurfaceKHR* surface) {
        return glfwCreateWindowSurface(instance, window, nullptr, surface);
    };
    auto ctx = Context::create(co);
    if (!ctx)
        return error(kExitFailure, ctx.error());
    DeviceHandles dh;
    dh.instance = (*ctx)->instance();
    dh.physicalDevice = (*ctx)->physicalDevice();
    dh.device = (*ctx)->device();
    dh.queueFamily = (*ctx)->queueFamily();
    dh.setObjectName = (*ctx)->nameFunction();
    RendererOptions ro;
    if (!o.backend.noCache)
        ro.pipelineCacheDir = pipelineCacheDir();
    auto renderer = Renderer::create(dh, ro);
    if (!renderer)
        return error(kExitFailure, renderer.error());
    int fbw = 0, fbh = 0;
    glfwGetFramebufferSize(window, &fbw, &fbh);
    auto presenter = view::Presenter::create(**ctx, **renderer, fbw, fbh);
    if (!presenter)
        return error(kExitFailure, presenter.error());

    ViewModel model(o, job.tf);
    model.panelVisible = !vo.noPanel;
    Input input;
    input.model = &model;
    glfwSetWindowUserPointer(window, &input);
    installCallbacks(window); // before the panel's, which chain to them
    std::unique_ptr<view::Panel> panel;
    if (!vo.noPanel) {
        auto p = view::Panel::create(**ctx, window, (*presenter)->panelPass(), (*presenter)->imageCount());
        if (!p)
            return error(kExitFailure, p.error());
        panel = std::move(*p);
        input.panel = panel.get();
    }
    ScriptPlayer script(std::move(events));
    Renderer& r = **renderer;
    view::Presenter& pr = **presenter;

    // The loaded volume on the device.
    GpuVolume gpuVolume;
    bool volumeHasGradients = false;
    auto upload = [&](const Volume& vol, bool gradients) -> Result<void> {
        if (auto d = pr.dropFrames(); !d)
            return d.failure();
        r.destroyVolume(gpuVolume);
        gpuVolume = GpuVolume();
        VolumeUpload up;
        up.queue = (*ctx)->queue();
        up.latticeGradients = gradients;
        up.packedNeighbours = o.backend.fetch == "packed" ||
                              (o.backend.fetch == "auto" && packedNeighbourBytes(vol) <= (std::uint64_t(1) << 30));
        // The images serve CC trilinear and BCC sheared; the other schemes render exactly.
        up.hardwareFiltering = o.backend.fetch == "hardware";
        auto v = r.createVolume(vol, up);
        if (!v && up.packedNeighbours && o.backend.fetch == "auto" && v.failure().code == ErrorCode::unsupported) {
            up.packedNeighbours = false; // auto: the device cannot hold the packed copies
            v = r.createVolume(vol, up);
        }
        if (!v)
            return v.failure();
        gpuVolume = *v;
        volumeHasGradients = gradients;
        return {};
    };
    model.histogram = view::histogramOf(job.volume);
    model.grid = job.volume.lattice.grid;
    model.boxMin = job.volume.boxMin;
    model.boxMax = job.volume.boxMax;
    // The volume's macrocells, built once per stack axis the view takes (the BCC schemes that
    // interpolate between planes skip more with the margins of the frame's axis; for the others
    // the three are one): a transfer-function edit only reclassifies them.
    std::array<MacrocellGrid, 3> cellsByAxis;
    auto cellsFor = [&](const RenderSettings& settings) -> const MacrocellGrid* {
        const glm::dvec3 dir = settings.camera.center - settings.camera.eye;
        if (!settings.skipEmpty || !(glm::length(dir) > 0.0))
            return nullptr; // no skipping, or a camera prepareFrame refuses
        const int axis = shearFrameWithOverrides(glm::normalize(dir), settings).axis;
        const MacrocellMargins need = macrocellMargins(job.scheme, axis);
        for (const MacrocellGrid& g : cellsByAxis)
            if (g.count() > 0 && g.margins == need)
                return &g;
        MacrocellGrid& g = cellsByAxis[std::size_t(std::clamp(axis, 0, 2))];
        g = buildMacrocells(job.volume, job.scheme, axis);
        return &g;
    };
    std::string volumeText = describe(job.volume, job.scheme);
    if (auto u = upload(job.volume, job.settings.shading.gradients == Gradients::Lattice); !u)
        return error(kExitFailure, u.error());

    std::uint64_t presentedKey = 0;
    double fullMs = -1.0; // the last full-quality render's time (or what a reduced one implies)
    int restFrames = 0;   // --frames: full-quality frames presented so far
    int panelFrames = 0;  // frames the panel still gets after an event (ImGui settles in a few)
    std::deque<Clock::time_point> presentTimes;
    Clock::time_point lastPresent{};
    bool lastInteractive = false;
    int interactiveFrames = 0;
    double interactiveMs = 0.0;
    std::vector<double> restRenderMs;
    view::PanelInfo info;
    bool needRecreate = false, drew = true;
    std::string scriptShot;
    std::string framesShot = vo.screenshot; // --frames N --screenshot FILE
    VolumeOptions loaded = o.volume; // what job.volume was loaded from
    RenderOptions lastGood = o;      // the last scene that made a frame, and its transfer function
    TransferFunction lastGoodTf = job.tf;

    while (!glfwWindowShouldClose(window) && !model.closeRequested) {
        input.event = false;
        if (drew || script.active() || !scriptShot.empty() || vo.frames > 0)
            glfwPollEvents();
        else // nothing to draw: sleep until an event, or until the view is due for refinement
            glfwWaitEventsTimeout(model.sinceChange() < 2 * kRestMs ? 0.02 : 0.25);
        drew = false;
        if (input.event && panel)
            panelFrames = 3;
        // The script waits while its screenshot is pending (taken once the view is at rest).
        if (auto ev = scriptShot.empty() ? script.step(input, window) : std::nullopt) {
            if (ev->kind == view::ScriptEvent::Kind::SaveScene) {
                if (auto sv = saveScene(model, ev->text); !sv)
                    return error(kExitFailure, "save-scene: " + sv.error());
            } else if (ev->kind == view::ScriptEvent::Kind::Scene) {
                // As the panel would: the options change, and the volume is reloaded.
                RenderOptions next = model.options;
                auto a = applyScene(ev->text, vo.script, next);
                // The edited function stays unless the fragment gives one.
                const auto fragment = nlohmann::json::parse(ev->text, nullptr, false);
                const bool newTf = fragment.is_object() && fragment.contains("transfer_function");
                auto tf = !a ? Result<TransferFunction>(a.failure()) : newTf ? loadTf(next.tf) : Result<TransferFunction>(model.tf);
                if (!tf)
                    return error(kExitUsage, vo.script + ":" + std::to_string(ev->line) + ": " + tf.error());
                model.options = next;
                model.tf = *tf;
                model.reload();
            } else {
                scriptShot = ev->text;
            }
        }
        if (!model.saveScenePath.empty()) {
            auto sv = saveScene(model, model.saveScenePath);
            model.status = sv ? "saved " + model.saveScenePath : sv.error();
            model.saveScenePath.clear();
        }
        glfwGetFramebufferSize(window, &fbw, &fbh);
        if (fbw == 0 || fbh == 0) // minimised: nothing to present to
            continue;
        if (input.resized || needRecreate || int(pr.extent().width) != fbw || int(pr.extent().height) != fbh) {
            if (auto c = pr.recreate(fbw, fbh); !c)
                return error(kExitFailure, c.error());
            if (panel)
                panel->setImageCount(pr.imageCount());
            input.resized = needRecreate = false;
            const std::string size = std::to_string(pr.extent().width) + "x" + std::to_string(pr.extent().height);
            if (model.options.size != size) {
                model.options.size = size;
                model.changed();
            }
        }

        // The scene: reloaded when the volume, grid or scheme changed.
        if (model.reloadPending()) {
            model.reloaded();
            auto next = prepareJob(model.scene());
            // The new volume or scheme must also make a frame with the other settings (a
            // plane-locked scheme refuses jitter, say) before it replaces what is shown.
            Result<Frame> check = next ? prepareFrame(next->volume, model.tf, next->settings, next->scheme)
                                       : Result<Frame>(next.failure());
            if (!check) {
                model.status = check.error();
                model.options.volume = loaded; // back to what is shown
            } else {
                job = std::move(*next);
                loaded = model.options.volume;
                lastGood = model.options;
                lastGoodTf = model.tf;
                model.histogram = view::histogramOf(job.volume);
                model.grid = job.volume.lattice.grid;
                model.boxMin = job.volume.boxMin;
                model.boxMax = job.volume.boxMax;
                cellsByAxis = {};
                volumeText = describe(job.volume, job.scheme);
                if (auto u = upload(job.volume, job.settings.shading.gradients == Gradients::Lattice); !u)
                    return error(kExitFailure, u.error());
                model.status = job.note;
            }
        }
        auto rs = renderSettings(model.options, job.volume);
        if (!rs) { // an edit the settings refuse: back to the last scene that rendered
            model.status = rs.error();
            model.options = lastGood;
            model.tf = lastGoodTf;
            model.changed();
            continue;
        }
        if ((rs->shading.gradients == Gradients::Lattice) != volumeHasGradients)
            if (auto u = upload(job.volume, rs->shading.gradients == Gradients::Lattice); !u)
                return error(kExitFailure, u.error());
        input.camera = rs->camera;
        input.height = fbh;

        // Reduced while anything changes: the reduction whose render takes about kInteractiveMs.
        const bool interacting = input.down[0] || input.down[1] || input.down[2] || model.sinceChange() < kRestMs;
        const int reduction =
            interacting ? std::clamp(int(std::ceil(std::sqrt((fullMs > 0.0 ? fullMs : 200.0) / kInteractiveMs))), 1, kMaxReduction)
                        : 1;
        const std::uint64_t key = model.version() * 16 + std::uint64_t(reduction);
        const bool atRest = !interacting && reduction == 1;
        const bool wantShot = !scriptShot.empty() || !model.screenshotPath.empty() ||
                              (vo.frames > 0 && restFrames + 1 >= vo.frames && !framesShot.empty());
        const bool framesLeft = vo.frames > 0 && restFrames < vo.frames;
        if (key == presentedKey && panelFrames == 0 && !(wantShot && atRest) && !framesLeft)
            continue;
        panelFrames = std::max(0, panelFrames - 1);

        auto slot = pr.nextSlot();
        if (!slot)
            return error(kExitFailure, slot.error());
        view::FrameSlot& fs = **slot;
        const bool render = fs.version != key || framesLeft;
        const auto t0 = Clock::now();
        if (render) {
            RenderSettings settings = *rs;
            settings.width = std::max(1, (settings.width + reduction - 1) / reduction);
            settings.height = std::max(1, (settings.height + reduction - 1) / reduction);
            auto frame = prepareFrame(job.volume, model.tf, settings, job.scheme, cellsFor(settings));
            if (!frame) { // an edit the renderer refuses: shown, and back to the last that rendered
                model.status = frame.error();
                model.options = lastGood;
                model.tf = lastGoodTf;
                model.changed();
                continue;
            }
            lastGood = model.options;
            lastGoodTf = model.tf;
            if (auto p = pr.prepare(fs, gpuVolume, *frame, key); !p)
                return error(kExitFailure, p.error());
        }
        info.reduction = reduction;
        info.volume = volumeText;
        const bool shot = wantShot && atRest;
        view::Presenter::Present what;
        what.render = render;
        what.screenshot = shot;
        if (panel) {
            panel->build(model, info);
            if (model.panelVisible)
                what.panel = [&](VkCommandBuffer cmd, VkFramebuffer fb, VkExtent2D extent) { panel->record(cmd, fb, extent); };
        }
        bool outOfDate = false;
        if (auto p = pr.present(fs, what, &outOfDate); !p)
            return error(kExitFailure, p.error());
        if (outOfDate) {
            needRecreate = true;
            fs.version = 0; // render it again
            continue;
        }
        drew = true;
        presentedKey = key;
        const auto now = Clock::now();
        if (interacting && lastInteractive) {
            ++interactiveFrames;
            interactiveMs += msBetween(lastPresent, now);
        }
        lastInteractive = interacting;
        lastPresent = now;
        presentTimes.push_back(now);
        while (!presentTimes.empty() && msBetween(presentTimes.front(), now) > 1000.0)
            presentTimes.pop_front();
        info.fps = double(presentTimes.size());
        if (render && atRest) { // a full-quality render: wait for it, for its time (and a screenshot)
            if (auto w = pr.wait(fs); !w)
                return error(kExitFailure, w.error());
            // Wall time from recording to completion (render, blit, panel): what the frame rate
            // depends on. (lavapipe's timestamps around the dispatch read near zero when the
            // command buffer also draws the panel.)
            const double ms = msBetween(t0, Clock::now());
            if (ms > 0.0) {
                fullMs = ms;
                restRenderMs.push_back(ms);
            }
            info.renderMs = ms;
        } else if (render) {
            info.renderMs = fullMs / double(reduction * reduction);
        }
        if (shot) {
            auto sh = pr.screenshot();
            if (!sh)
                return error(kExitFailure, sh.error());
            std::string& path = !scriptShot.empty() ? scriptShot : !model.screenshotPath.empty() ? model.screenshotPath : framesShot;
            if (auto w = savePng(path, sh->width, sh->height, sh->rgba); !w)
                return error(kExitFailure, w.error());
            if (&path == &model.screenshotPath)
                model.status = "wrote " + path;
            if (&path != &framesShot)
                path.clear();
        }
        if (atRest && vo.frames > 0 && ++restFrames >= vo.frames && !script.active())
            break;
    }
    if (o.stats) {
        nlohmann::json j;
        j["device"] = (*ctx)->deviceName();
        j["interactive_frames"] = interactiveFrames;
        j["interactive_fps"] = interactiveMs > 0.0 ? 1000.0 * interactiveFrames / interactiveMs : 0.0;
        j["rest_frames"] = restRenderMs.size();
        std::sort(restRenderMs.begin(), restRenderMs.end());
        j["rest_render_ms"] = restRenderMs.empty() ? 0.0 : restRenderMs[restRenderMs.size() / 2];
        std::printf("%s\n", j.dump().c_str());
    }
    return kExitOk;
}

int runView(const ViewOptions& vo, const CLI::App& cmd)
{
    auto eff = effectiveOptions(cmd, vo.render);
    if (!eff)
        return error(kExitUsage, eff.error());
    const RenderOptions& o = *eff;
    if (!o.backend.vulkan())
        return error(kExitUsage, "view renders with Vulkan (--backend vulkan)");
    if (auto c = o.backend.check(); !c)
        return error(kExitUsage, c.error());
    if (vo.frames < 0)
        return error(kExitUsage, "--frames must be positive");
    if (!vo.screenshot.empty() && vo.frames == 0)
        return error(kExitUsage, "--screenshot needs --frames N (the screenshot is of the N-th frame at rest)");
    std::vector<view::ScriptEvent> events;
    if (!vo.script.empty()) {
        auto s = view::loadScript(vo.script);
        if (!s)
            return error(kExitUsage, s.error());
        events = std::move(*s);
    }
    auto job = prepareJob(o);
    if (!job)
        return error(kExitUsage, job.error());
    if (!job->note.empty())
        std::fprintf(stderr, "bccray: note: %s\n", job->note.c_str());
    auto log = std::make_shared<std::vector<std::string>>();
    const int code = runWindow(vo, o, std::move(*job), std::move(events), log);
    // Everything is released now: the validation layer has also seen the teardown.
    if (code == kExitOk && o.backend.validate && !log->empty())
        return error(kExitValidation, "the validation layer reported " + std::to_string(log->size()) + " message(s)");
    return code;
}

} // namespace

void addViewCommand(CLI::App& app, int* exitCode)
{
    auto o = std::make_shared<ViewOptions>();
    CLI::App* cmd = app.add_subcommand("view", "Look at a volume in a window: orbit, zoom, pan, edit the scene");
    addRenderFlags(*cmd, o->render);
    cmd->add_option("--script", o->script, "Play timed input events from FILE (docs/viewer.md)");
    cmd->add_option("--frames", o->frames, "Render N frames at rest, then exit (with --screenshot: write the last)");
    cmd->add_option("--screenshot", o->screenshot, "With --frames: the last presented image to FILE (PNG)");
    cmd->add_flag("--no-panel", o->noPanel, "No panel over the image");
    cmd->callback([o, cmd, exitCode] { *exitCode = runView(*o, *cmd); });
}

} // namespace bccray::cli
