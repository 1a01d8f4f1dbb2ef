// The Renderer's public calls: creation on the application's device, the handle checks, and the
// guard that turns what the standard library throws inside into an error.
#include <bccray/renderer.hpp>

#include <exception>
#include <new>
#include <string>
#include <vector>

#include "frame_access.hpp"
#include "renderer_impl.hpp"
#include "vk_util.hpp"

namespace bccray {

namespace {

// No exception leaves the API: what the standard library throws inside (allocation failure)
// becomes an error.
template <class F>
auto guarded(const char* what, F&& f) noexcept -> decltype(f())
{
    try {
        return f();
    } catch (const std::bad_alloc&) {
        return Error{ErrorCode::out_of_host_memory, VK_ERROR_OUT_OF_HOST_MEMORY,
                     std::string(what) + ": out of host memory"};
    } catch (const std::exception& e) {
        return Error{ErrorCode::internal, 0, std::string(what) + ": " + e.what()};
    } catch (...) {
        return Error{ErrorCode::internal, 0, std::string(what) + ": unexpected exception"};
    }
}

Error notThis(const char* what)
{
    return fail(std::string("the ") + what + " is not this renderer's, or was destroyed");
}

template <class Map>
auto* lookup(Map& map, std::uint64_t id, const void* owner, const void* self)
{
    auto it = owner == self ? map.find(id) : map.end();
    return it == map.end() ? nullptr : &it->second;
}

} // namespace

Result<void> Renderer::Impl::init(const DeviceHandles& handles, const RendererOptions& options)
{
    auto fns = VulkanFunctions::load(handles.getInstanceProcAddr, handles.instance, handles.device);
    if (!fns)
        return fns.failure();
    dev.vk = *fns;
    dev.h = handles;
    dev.alloc = handles.allocator;
    dev.vk.GetPhysicalDeviceProperties(handles.physicalDevice, &dev.props);
    const VkPhysicalDeviceProperties& props = dev.props;
    if (props.apiVersion < VK_API_VERSION_1_2)
        return fail(ErrorCode::unsupported, "bccray needs a Vulkan 1.2 device; " + std::string(props.deviceName) +
                                                " is Vulkan " + std::to_string(VK_API_VERSION_MAJOR(props.apiVersion)) +
                                                "." + std::to_string(VK_API_VERSION_MINOR(props.apiVersion)));
    std::uint32_t n = 0;
    dev.vk.GetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, nullptr);
    std::vector<VkQueueFamilyProperties> fams(n);
    dev.vk.GetPhysicalDeviceQueueFamilyProperties(handles.physicalDevice, &n, fams.data());
    if (handles.queueFamily >= n)
        return fail("queue family " + std::to_string(handles.queueFamily) + " does not exist on this device");
    if (!(fams[handles.queueFamily].queueFlags & VK_QUEUE_COMPUTE_BIT))
        return fail("queue family " + std::to_string(handles.queueFamily) + " has no compute queues");
    timestampBits = fams[handles.queueFamily].timestampValidBits;
    if (auto e = mem.init(dev, options.stageUploads); !e)
        return e;
    return pipes.init(dev, options.pipelineCacheDir);
}

Renderer::Impl::~Impl()
{
    if (!dev.vk.DestroyPipeline)
        return; // the functions never loaded: nothing was made
    reg.releaseAll(dev);
    pipes.destroy();
}

Renderer::Renderer() : impl_(new Impl()) {}

Renderer::~Renderer() = default;

Result<std::unique_ptr<Renderer>> Renderer::create(const DeviceHandles& handles, const RendererOptions& options)
{
    return guarded("creating the renderer", [&]() -> Result<std::unique_ptr<Renderer>> {
        if (!handles.instance || !handles.physicalDevice || !handles.device)
            return fail("renderer needs an instance, a physical device and a device");
        std::unique_ptr<Renderer> r(new Renderer());
        if (auto e = r->impl_->init(handles, options); !e)
            return e.failure(); // the destructor releases what init made
        return r;
    });
}

Result<GpuVolume> Renderer::createVolume(const Volume& vol, const VolumeUpload& upload)
{
    return guarded("uploading the volume", [&]() -> Result<GpuVolume> {
        auto id = impl_->createVolume(vol, upload);
        if (!id)
            return id.failure();
        return GpuVolume(*id, impl_.get());
    });
}

Result<void> Renderer::finishUpload(GpuVolume v)
{
    return guarded("finishing an upload", [&]() -> Result<void> {
        VolumeData* d = lookup(impl_->volumes, v.id_, v.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        impl_->finishUpload(*d);
        return {};
    });
}

void Renderer::destroyVolume(GpuVolume v)
{
    if (VolumeData* d = lookup(impl_->volumes, v.id_, v.owner_, impl_.get()))
        impl_->destroyVolume(*d);
}

Result<VolumeInfo> Renderer::volumeInfo(GpuVolume v) const
{
    return guarded("querying a volume", [&]() -> Result<VolumeInfo> {
        const VolumeData* d = lookup(impl_->volumes, v.id_, v.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        VolumeInfo info;
        info.lattice = d->lattice;
        info.type = d->type;
        info.samples = d->lattice.sampleCount();
        info.bricks = d->brickCount;
        for (int b = 0; b < d->brickCount; ++b)
            info.bytes += d->bricks[b].size;
        info.uploadPending = d->staging[0].buffer != VK_NULL_HANDLE || d->filteredStaging.buffer != VK_NULL_HANDLE;
        info.hardwareFiltering = d->hasFilteredImages();
        info.deviceBytes = impl_->bytesOf(*d);
        return info;
    });
}

Result<void> Renderer::preparePipeline(GpuVolume vol, const Frame& frame)
{
    return guarded("creating a pipeline", [&]() -> Result<void> {
        const VolumeData* d = lookup(impl_->volumes, vol.id_, vol.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        auto p = impl_->pipes.kernelPipeline(impl_->pipes.raycast, frame.scheme(),
                                            Variant::of(frame, d->brickCount, d->brickShift, d->packedView != VK_NULL_HANDLE,
                                                        d->hasFilteredImages()));
        if (!p)
            return p.failure();
        return {};
    });
}

Result<GpuFrame> Renderer::createFrame(GpuVolume vol, const Frame& frame, const FrameOptions& options)
{
    return guarded("creating a frame", [&]() -> Result<GpuFrame> {
        const VolumeData* d = lookup(impl_->volumes, vol.id_, vol.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        auto id = impl_->createFrame(*d, frame, options);
        if (!id)
            return id.failure();
        return GpuFrame(*id, impl_.get());
    });
}

Result<void> Renderer::updateFrame(GpuFrame f, const Frame& frame)
{
    return guarded("updating a frame", [&]() -> Result<void> {
        FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        auto it = impl_->volumes.find(fd->volume);
        if (it == impl_->volumes.end())
            return fail("the frame's volume was destroyed: updateFrame(frame, volume, ...) gives it another");
        return impl_->writeFrame(*fd, it->second, frame);
    });
}

Result<void> Renderer::updateFrame(GpuFrame f, GpuVolume vol, const Frame& frame)
{
    return guarded("updating a frame", [&]() -> Result<void> {
        FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        const VolumeData* d = lookup(impl_->volumes, vol.id_, vol.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        return impl_->writeFrame(*fd, *d, frame);
    });
}

Result<void> Renderer::setTarget(GpuFrame f, const RenderTarget& target)
{
    return guarded("setting the render target", [&]() -> Result<void> {
        FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        return impl_->bindTarget(*fd, target);
    });
}

void Renderer::destroyFrame(GpuFrame f)
{
    if (FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get()))
        impl_->destroyFrame(*fd);
}

Result<FrameInfo> Renderer::frameInfo(GpuFrame f) const
{
    return guarded("querying a frame", [&]() -> Result<FrameInfo> {
        const FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        FrameInfo info;
        info.width = fd->width;
        info.height = fd->height;
        info.scheme = fd->scheme;
        info.volume = GpuVolume(fd->volume, impl_.get());
        info.volumeAlive = impl_->volumes.count(fd->volume) == 1;
        info.timestamps = fd->timestamps != VK_NULL_HANDLE;
        info.hardwareFiltering = fd->filtered;
        info.target = fd->target.kind;
        info.deviceBytes = impl_->bytesOf(*fd);
        return info;
    });
}

Result<void> Renderer::recordRender(VkCommandBuffer cmd, GpuFrame f, const RenderOptions& options) const
{
    return guarded("recording a render", [&]() -> Result<void> {
        const FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        if (impl_->volumes.count(fd->volume) == 0)
            return fail("the frame's volume was destroyed: updateFrame(frame, volume, ...) gives it another");
        if (!cmd)
            return fail("recordRender needs a command buffer");
        impl_->recordRender(cmd, *fd, options.warmup);
        return {};
    });
}

Result<RenderOutput> Renderer::readback(GpuFrame f) const
{
    return guarded("reading the image back", [&]() -> Result<RenderOutput> {
        const FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        return impl_->readback(*fd);
    });
}

Result<double> Renderer::renderMilliseconds(GpuFrame f) const
{
    return guarded("reading the timestamps", [&]() -> Result<double> {
        const FrameData* fd = lookup(impl_->frames, f.id_, f.owner_, impl_.get());
        if (!fd)
            return notThis("frame");
        return impl_->renderMilliseconds(*fd);
    });
}

Result<GpuProbe> Renderer::createProbe(GpuVolume vol, const ProbeFrame& at, Scheme scheme,
                                       std::size_t capacity)
{
    return guarded("creating a probe", [&]() -> Result<GpuProbe> {
        const VolumeData* d = lookup(impl_->volumes, vol.id_, vol.owner_, impl_.get());
        if (!d)
            return notThis("volume");
        auto id = impl_->createProbe(*d, detail::paramsOf(at), scheme, capacity);
        if (!id)
            return id.failure();
        return GpuProbe(*id, impl_.get());
    });
}

void Renderer::destroyProbe(GpuProbe p)
{
    if (ProbeData* d = lookup(impl_->probes, p.id_, p.owner_, impl_.get()))
        impl_->destroyProbe(*d);
}

std::size_t Renderer::maxProbeBatch() const
{
    return impl_->maxProbeBatch();
}

Result<void> Renderer::setProbePoints(GpuProbe p, std::span<const glm::vec3> points)
{
    return guarded("writing probe points", [&]() -> Result<void> {
        ProbeData* d = lookup(impl_->probes, p.id_, p.owner_, impl_.get());
        if (!d)
            return notThis("probe");
        if (points.size() > d->capacity)
            return fail(std::to_string(points.size()) + " points exceed the probe's capacity of " +
                        std::to_string(d->capacity));
        impl_->setProbePoints(*d, points);
        return {};
    });
}

Result<void> Renderer::recordProbe(VkCommandBuffer cmd, GpuProbe p) const
{
    return guarded("recording a probe", [&]() -> Result<void> {
        const ProbeData* d = lookup(impl_->probes, p.id_, p.owner_, impl_.get());
        if (!d)
            return notThis("probe");
        if (!cmd)
            return fail("recordProbe needs a command buffer");
        impl_->recordProbe(cmd, *d);
        return {};
    });
}

Result<std::span<const float>> Renderer::probeValues(GpuProbe p) const
{
    return guarded("reading probe values", [&]() -> Result<std::span<const float>> {
        const ProbeData* d = lookup(impl_->probes, p.id_, p.owner_, impl_.get());
        if (!d)
            return notThis("probe");
        return std::span<const float>(static_cast<const float*>(d->values.mapped), d->count);
    });
}

Result<ProbeInfo> Renderer::probeInfo(GpuProbe p) const
{
    return guarded("querying a probe", [&]() -> Result<ProbeInfo> {
        const ProbeData* d = lookup(impl_->probes, p.id_, p.owner_, impl_.get());
        if (!d)
            return notThis("probe");
        ProbeInfo info;
        info.scheme = d->scheme;
        info.capacity = d->capacity;
        info.count = d->count;
        info.deviceBytes = d->params.allocated + d->points.allocated + d->values.allocated;
        return info;
    });
}

RendererStats Renderer::stats() const
{
    RendererStats s;
    s.volumes = int(impl_->volumes.size());
    s.frames = int(impl_->frames.size());
    s.probes = int(impl_->probes.size());
    s.ownedHandles = impl_->reg.size();
    s.pipelines = impl_->pipes.count();
    s.allocations = impl_->mem.allocations();
    s.deviceBytes = impl_->mem.bytes();
    return s;
}

} // namespace bccray
