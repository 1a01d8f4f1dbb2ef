#include "panel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include <vulkan/vulkan.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>
#include <imgui_stdlib.h>

#include "image.hpp"
#include "render_setup.hpp"
#include "vk_util.hpp"

namespace bccray::view {

namespace {

// Presets over the histogram's range [lo, hi] (values as fractions of it).
struct Preset
{
    const char* name;
    std::vector<std::array<double, 5>> points; // fraction, r, g, b, a
};

const std::vector<Preset>& presets()
{
    static const std::vector<Preset> p = {
        {"grey ramp", {{0.0, 0, 0, 0, 0}, {1.0, 1, 1, 1, 0.4}}},
        {"soft tissue and bone", {{0.0, 0, 0, 0, 0}, {0.25, 0, 0, 0, 0}, {0.35, 0.8, 0.45, 0.35, 0.05},
                                  {0.6, 0.9, 0.8, 0.7, 0.1}, {0.75, 1, 1, 0.95, 0.6}, {1.0, 1, 1, 1, 0.9}}},
        {"one band", {{0.0, 0, 0, 0, 0}, {0.45, 0.2, 0.5, 1, 0}, {0.5, 0.9, 0.9, 1, 0.8}, {0.55, 1, 0.6, 0.2, 0},
                      {1.0, 0, 0, 0, 0}}},
        {"rainbow", {{0.0, 0, 0, 1, 0}, {0.25, 0, 1, 1, 0.05}, {0.5, 0, 1, 0, 0.1}, {0.75, 1, 1, 0, 0.2},
                     {1.0, 1, 0, 0, 0.4}}},
    };
    return p;
}

bool combo(const char* label, std::string& value, const std::vector<std::string>& items)
{
    bool changed = false;
    if (ImGui::BeginCombo(label, value.c_str())) {
        for (const std::string& item : items) {
            const bool selected = item == value;
            if (ImGui::Selectable(item.c_str(), selected) && !selected) {
                value = item;
                changed = true;
            }
        }
        ImGui::EndCombo();
    }
    return changed;
}

std::vector<std::string> schemeList(Grid grid)
{
    std::vector<std::string> names;
    for (Scheme s : allSchemes())
        if (schemeGrid(s) == grid)
            names.emplace_back(interpName(s));
    return names;
}

bool colour(const char* label, std::string& text)
{
    auto v = cli::parseVec3(label, text);
    float c[3] = {0, 0, 0};
    if (v)
        for (int i = 0; i < 3; ++i)
            c[i] = float((*v)[i]);
    if (!ImGui::ColorEdit3(label, c))
        return false;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g", double(c[0]), double(c[1]), double(c[2]));
    text = buf;
    return true;
}

} // namespace

Result<std::unique_ptr<Panel>> Panel::create(const Context& ctx, GLFWwindow* window, VkRenderPass pass,
                                             std::uint32_t imageCount)
{
    std::unique_ptr<Panel> p(new Panel());
    p->device_ = ctx.device();
    p->pass_ = pass;
    const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 4};
    VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    dpi.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
    dpi.maxSets = 4;
    dpi.poolSizeCount = 1;
    dpi.pPoolSizes = &size;
    if (VkResult r = vkCreateDescriptorPool(p->device_, &dpi, nullptr, &p->pool_); r != VK_SUCCESS)
        return vk::error("vkCreateDescriptorPool (panel)", r);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    p->context_ = true;
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr; // no imgui.ini in the working directory
    ImGui::StyleColorsDark();
    ImGui::GetStyle().Alpha = 0.92f;
    if (!ImGui_ImplGlfw_InitForVulkan(window, true))
        return fail(ErrorCode::unsupported, "the panel's GLFW backend failed to start");
    p->glfw_ = true;
    ImGui_ImplVulkan_InitInfo info{};
    info.Instance = ctx.instance();
    info.PhysicalDevice = ctx.physicalDevice();
    info.Device = ctx.device();
    info.QueueFamily = ctx.queueFamily();
    info.Queue = ctx.queue();
    info.DescriptorPool = p->pool_;
    info.MinImageCount = std::max(2u, imageCount);
    info.ImageCount = std::max(2u, imageCount);
    info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
    if (!ImGui_ImplVulkan_Init(&info, pass))
        return fail(ErrorCode::unsupported, "the panel's Vulkan backend failed to start");
    p->vulkan_ = true;

    // The font atlas, uploaded once.
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.queueFamilyIndex = ctx.queueFamily();
    if (VkResult r = vkCreateCommandPool(p->device_, &pci, nullptr, &pool); r != VK_SUCCESS)
        return vk::error("vkCreateCommandPool (panel)", r);
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    VkResult r = vkAllocateCommandBuffers(p->device_, &ai, &cmd);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    if (r == VK_SUCCESS)
        r = vkBeginCommandBuffer(cmd, &bi);
    if (r == VK_SUCCESS) {
        ImGui_ImplVulkan_CreateFontsTexture(cmd);
        r = vkEndCommandBuffer(cmd);
    }
    if (r == VK_SUCCESS) {
        VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        si.commandBufferCount = 1;
        si.pCommandBuffers = &cmd;
        r = vkQueueSubmit(ctx.queue(), 1, &si, VK_NULL_HANDLE);
    }
    if (r == VK_SUCCESS)
        r = vkQueueWaitIdle(ctx.queue());
    vkDestroyCommandPool(p->device_, pool, nullptr);
    if (r != VK_SUCCESS)
        return vk::error("uploading the panel's font", r);
    ImGui_ImplVulkan_DestroyFontUploadObjects();
    return p;
}

Panel::~Panel()
{
    if (device_)
        vkDeviceWaitIdle(device_);
    if (vulkan_)
        ImGui_ImplVulkan_Shutdown();
    if (glfw_)
        ImGui_ImplGlfw_Shutdown();
    if (context_)
        ImGui::DestroyContext();
    if (pool_)
        vkDestroyDescriptorPool(device_, pool_, nullptr);
}

void Panel::setImageCount(std::uint32_t n)
{
    ImGui_ImplVulkan_SetMinImageCount(std::max(2u, n));
}

bool Panel::wantsMouse() const
{
    return ImGui::GetIO().WantCaptureMouse;
}

bool Panel::wantsKeyboard() const
{
    return ImGui::GetIO().WantCaptureKeyboard;
}

void Panel::record(VkCommandBuffer cmd, VkFramebuffer framebuffer, VkExtent2D extent)
{
    VkRenderPassBeginInfo rbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    rbi.renderPass = pass_;
    rbi.framebuffer = framebuffer;
    rbi.renderArea.extent = extent;
    vkCmdBeginRenderPass(cmd, &rbi, VK_SUBPASS_CONTENTS_INLINE);
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd);
    vkCmdEndRenderPass(cmd);
}

void Panel::build(ViewModel& m, const PanelInfo& info)
{
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    if (!m.panelVisible) {
        ImGui::Render();
        return;
    }
    cli::RenderOptions& o = m.options;
    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    // As tall as the window allows (the panel scrolls), at most what it holds.
    ImGui::SetNextWindowSize(ImVec2(340, std::min(620.0f, ImGui::GetIO().DisplaySize.y - 16.0f)), ImGuiCond_FirstUseEver);
    ImGui::Begin("bccray", nullptr);
    ImGui::Text("%s", info.volume.c_str());
    ImGui::Text("%.1f frames/s  %.1f ms  %s", info.fps, info.renderMs,
                info.reduction > 1 ? ("1/" + std::to_string(info.reduction) + " size").c_str() : "full quality");

    if (ImGui::CollapsingHeader("Volume", ImGuiTreeNodeFlags_DefaultOpen)) {
        if (volumePath_.empty())
            volumePath_ = o.volume.file;
        ImGui::InputText("file", &volumePath_);
        ImGui::SameLine();
        if (ImGui::Button("Open")) {
            o.volume.file = volumePath_;
            o.volume.grid.clear(); // the file's own lattice
            o.volume.interp.clear();
            m.reload();
        }
        std::string grid = o.volume.grid.empty() ? (o.volume.file.empty() ? "bcc" : "file's") : o.volume.grid;
        if (combo("grid", grid, {"cc", "bcc"})) {
            o.volume.grid = grid;
            o.volume.interp.clear();
            m.reload();
        }
        const Grid g = grid == "cc" ? Grid::CC : grid == "bcc" ? Grid::BCC : m.grid;
        std::string interp = o.volume.interp.empty() ? std::string(interpName(defaultScheme(g))) : o.volume.interp;
        if (combo("scheme", interp, schemeList(g))) {
            o.volume.interp = interp;
            m.reload();
        }
    }
    if (ImGui::CollapsingHeader("Rendering", ImGuiTreeNodeFlags_DefaultOpen)) {
        bool any = false;
        any |= combo("mode", o.mode, {"dvr", "mip", "iso"});
        if (o.mode == "iso") {
            float iso = float(o.iso);
            if (ImGui::SliderFloat("iso value", &iso, float(m.histogram.lo), float(m.histogram.hi))) {
                o.iso = iso;
                any = true;
            }
            any |= colour("iso colour", o.isoColor);
        }
        bool phong = o.shading == "phong";
        if (ImGui::Checkbox("shading", &phong)) {
            o.shading = phong ? "phong" : "none";
            any = true;
        }
        if (phong)
            any |= combo("normals", o.gradients, {"reconstruction", "lattice"});
        any |= combo("classification", o.classification, {"post", "pre"});
        float step = float(o.step);
        if (ImGui::SliderFloat("step", &step, 0.05f, 2.0f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
            o.step = step;
            any = true;
        }
        float ert = float(o.ert);
        if (ImGui::SliderFloat("early termination", &ert, 0.5f, 1.0f, "%.3f")) {
            o.ert = ert;
            any = true;
        }
        any |= colour("background", o.background);
        float fov = float(o.orbit.fovDeg);
        if (ImGui::SliderFloat("field of view", &fov, 5.0f, 90.0f, "%.1f deg")) {
            o.orbit.fovDeg = fov;
            any = true;
        }
        if (ImGui::Button("Reset view"))
            m.resetView();
        if (any)
            m.changed();
    }
    if (ImGui::CollapsingHeader("Clipping"))
        if (editClipping(m))
            m.changed();
    if (ImGui::CollapsingHeader("Transfer function", ImGuiTreeNodeFlags_DefaultOpen))
        if (editTransferFunction(m))
            m.changed();
    if (ImGui::CollapsingHeader("Save", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::InputText("##scene", &scenePath_);
        ImGui::SameLine();
        if (ImGui::Button("Save scene"))
            m.saveScenePath = scenePath_;
        ImGui::InputText("##shot", &shotPath_);
        ImGui::SameLine();
        if (ImGui::Button("Screenshot"))
            m.screenshotPath = shotPath_;
    }
    if (!m.status.empty())
        ImGui::TextWrapped("%s", m.status.c_str());
    ImGui::End();
    ImGui::Render();
}

bool Panel::editClipping(ViewModel& m)
{
    cli::RenderOptions& o = m.options;
    bool changed = false;
    // The box: a range per axis within the volume's region.
    bool box = !o.clipBox.empty();
    glm::dvec3 lo = m.boxMin, hi = m.boxMax;
    if (box)
        if (auto b = cli::parseBox("clip box", o.clipBox))
            std::tie(lo, hi) = *b;
    changed |= ImGui::Checkbox("clip box", &box);
    if (box) {
        const char* axes[] = {"x range", "y range", "z range"};
        for (int a = 0; a < 3; ++a) {
            float l = float(lo[a]), h = float(hi[a]);
            const float span = float(m.boxMax[a] - m.boxMin[a]);
            if (ImGui::DragFloatRange2(axes[a], &l, &h, span / 200.0f, float(m.boxMin[a]), float(m.boxMax[a]), "%.3f")) {
                lo[a] = l;
                hi[a] = std::max(double(h), double(l) + 1e-3 * double(span));
                changed = true;
            }
        }
    }
    if (changed) {
        if (box) {
            char buf[256];
            std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
            o.clipBox = buf;
        } else {
            o.clipBox.clear();
        }
    }
    // One plane through the volume: its normal and its offset from the centre.
    bool plane = !o.clipPlanes.empty();
    glm::dvec4 pl(1.0, 0.0, 0.0, 0.0);
    if (plane)
        if (auto ps = cli::parsePlanes("clip planes", o.clipPlanes); ps && !ps->empty())
            pl = ps->front();
    bool planeChanged = ImGui::Checkbox("clip plane", &plane);
    if (plane) {
        const glm::dvec3 c = 0.5 * (m.boxMin + m.boxMax);
        glm::dvec3 n(pl);
        const double len = glm::length(n);
        n /= len;
        // pl.w = -n . (c + offset n) for the plane offset from the centre along its normal.
        float offset = float(-(pl.w / len) - glm::dot(n, c));
        float nf[3] = {float(n.x), float(n.y), float(n.z)};
        const float r = float(0.5 * glm::length(m.boxMax - m.boxMin));
        planeChanged |= ImGui::SliderFloat3("normal", nf, -1.0f, 1.0f, "%.2f");
        planeChanged |= ImGui::SliderFloat("offset", &offset, -r, r, "%.3f");
        glm::dvec3 nn(nf[0], nf[1], nf[2]);
        if (glm::length(nn) < 1e-3)
            nn = glm::dvec3(1.0, 0.0, 0.0);
        nn = glm::normalize(nn);
        pl = glm::dvec4(nn, -glm::dot(nn, c + double(offset) * nn));
    }
    if (planeChanged) {
        if (plane) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g", pl.x, pl.y, pl.z, pl.w);
            o.clipPlanes = buf;
        } else {
            o.clipPlanes.clear();
        }
        changed = true;
    }
    return changed;
}

bool Panel::editTransferFunction(ViewModel& m)
{
    TransferFunction& tf = m.tf;
    const Histogram& h = m.histogram;
    bool changed = false;
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    const ImVec2 size(std::max(ImGui::GetContentRegionAvail().x, 100.0f), 130.0f);
    ImGui::InvisibleButton("tf", size, ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    const bool hovered = ImGui::IsItemHovered();
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 end(origin.x + size.x, origin.y + size.y);
    dl->AddRectFilled(origin, end, IM_COL32(25, 25, 30, 255));
    // The histogram, log scale.
    const double logMax = std::log1p(h.maxCount);
    const float bw = size.x / float(h.counts.size());
    for (std::size_t i = 0; i < h.counts.size(); ++i) {
        if (h.counts[i] <= 0.0 || logMax <= 0.0)
            continue;
        const float f = float(std::log1p(h.counts[i]) / logMax);
        dl->AddRectFilled(ImVec2(origin.x + bw * float(i), end.y - f * size.y), ImVec2(origin.x + bw * float(i + 1), end.y),
                          IM_COL32(90, 90, 100, 255));
    }
    auto toX = [&](double v) { return origin.x + float((v - h.lo) / (h.hi - h.lo)) * size.x; };
    auto toY = [&](double a) { return end.y - float(a) * size.y; };
    auto fromX = [&](float x) { return h.lo + double((x - origin.x) / size.x) * (h.hi - h.lo); };
    auto fromY = [&](float y) { return std::clamp(double((end.y - y) / size.y), 0.0, 1.0); };
    auto& pts = tf.points;
    // The opacity curve, and each point in its colour.
    for (std::size_t i = 0; i + 1 < pts.size(); ++i)
        dl->AddLine(ImVec2(toX(pts[i].value), toY(pts[i].rgba.a)), ImVec2(toX(pts[i + 1].value), toY(pts[i + 1].rgba.a)),
                    IM_COL32(230, 230, 230, 255), 1.5f);
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const ImU32 c = IM_COL32(int(pts[i].rgba.r * 255), int(pts[i].rgba.g * 255), int(pts[i].rgba.b * 255), 255);
        const ImVec2 at(toX(pts[i].value), toY(pts[i].rgba.a));
        dl->AddCircleFilled(at, 5.0f, c);
        dl->AddCircle(at, 5.5f, int(i) == selected_ ? IM_COL32(255, 220, 0, 255) : IM_COL32(255, 255, 255, 255));
    }
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    auto pointUnder = [&]() {
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const float dx = mouse.x - toX(pts[i].value), dy = mouse.y - toY(pts[i].rgba.a);
            if (dx * dx + dy * dy <= 49.0f)
                return int(i);
        }
        return -1;
    };
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
        selected_ = pointUnder();
        if (selected_ < 0) { // a new point, in the function's colour there
            TfPoint p;
            p.value = fromX(mouse.x);
            p.rgba = tf.evaluate(p.value);
            p.rgba.a = fromY(mouse.y);
            auto at = std::upper_bound(pts.begin(), pts.end(), p.value,
                                       [](double v, const TfPoint& q) { return v < q.value; });
            selected_ = int(at - pts.begin());
            pts.insert(at, p);
            changed = true;
        }
        dragging_ = true;
    }
    if (!ImGui::IsMouseDown(ImGuiMouseButton_Left))
        dragging_ = false;
    if (dragging_ && selected_ >= 0 && selected_ < int(pts.size()) && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
        const double lo = selected_ > 0 ? pts[std::size_t(selected_ - 1)].value : h.lo;
        const double hi = selected_ + 1 < int(pts.size()) ? pts[std::size_t(selected_ + 1)].value : h.hi;
        TfPoint& p = pts[std::size_t(selected_)];
        p.value = std::clamp(fromX(mouse.x), std::min(lo, hi), std::max(lo, hi));
        p.rgba.a = fromY(mouse.y);
        changed = true;
    }
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right)) {
        const int i = pointUnder();
        if (i >= 0 && pts.size() > 2) {
            pts.erase(pts.begin() + i);
            selected_ = -1;
            changed = true;
        }
    }
    ImGui::TextDisabled("click: add or pick a point, drag: move it, right-click: remove it");
    if (selected_ >= 0 && selected_ < int(pts.size())) {
        TfPoint& p = pts[std::size_t(selected_)];
        float c[3] = {float(p.rgba.r), float(p.rgba.g), float(p.rgba.b)};
        if (ImGui::ColorEdit3("point colour", c)) {
            p.rgba.r = c[0];
            p.rgba.g = c[1];
            p.rgba.b = c[2];
            changed = true;
        }
        float a = float(p.rgba.a);
        if (ImGui::SliderFloat("point opacity", &a, 0.0f, 1.0f, "%.4f", ImGuiSliderFlags_Logarithmic)) {
            p.rgba.a = a;
            changed = true;
        }
    }
    if (ImGui::BeginCombo("preset", "apply a preset")) {
        for (const Preset& preset : presets())
            if (ImGui::Selectable(preset.name)) {
                pts.clear();
                for (const auto& q : preset.points) {
                    TfPoint p;
                    p.value = h.lo + q[0] * (h.hi - h.lo);
                    p.rgba = glm::dvec4(q[1], q[2], q[3], q[4]);
                    pts.push_back(p);
                }
                selected_ = -1;
                changed = true;
            }
        ImGui::EndCombo();
    }
    return changed;
}

} // namespace bccray::view
