// fault_injection.hpp - failures injected under the renderer and the submit layer, for
// test_faults.cpp. A session opened with injectInstanceProcAddr as its vkGetInstanceProcAddr
// (ContextOptions::getInstanceProcAddr) passes every call on to the loader, except the n-th call
// of one function (g_inj.arm), which fails with the code a driver would return (failureOf).
#pragma once

#include <doctest/doctest.h>

#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "support.hpp"

namespace bccray::test::faults {

// The functions that can fail, and how.
enum Fn
{
    AllocateMemory,
    CreateBuffer,
    CreateBufferView,
    MapMemory,
    CreateDescriptorPool,
    AllocateDescriptorSets,
    CreateShaderModule,
    CreateComputePipelines,
    CreateQueryPool,
    CreateCommandPool,
    CreateFence,
    QueueSubmit,
    WaitForFences,
    GetQueryPoolResults,
    CreateDescriptorSetLayout,
    CreatePipelineLayout,
    CreatePipelineCache,
    BindBufferMemory,
    AllocateCommandBuffers,
    BeginCommandBuffer,
    EndCommandBuffer,
    ResetFences,
    ResetCommandBuffer,
    CreateImage,
    CreateImageView,
    BindImageMemory,
    CreateSampler,
    FnCount
};

extern const char* const kFnNames[FnCount];

// What a failing call returns: out of device memory for allocations, out of host memory for
// the other objects, device lost for the queue, the fence and the queries.
VkResult failureOf(Fn f);

// The interposer's state (the functions it hands out are plain C functions).
struct Injector
{
    PFN_vkGetDeviceProcAddr realDeviceProcAddr = nullptr;
    std::map<std::string, PFN_vkVoidFunction> real;
    int calls[FnCount] = {};
    Fn failing = FnCount; // none
    int failAt = -1;      // the index of the call of `failing` that fails

    void arm(Fn f, int n)
    {
        std::memset(calls, 0, sizeof(calls));
        failing = f;
        failAt = n;
    }
    void disarm() { arm(FnCount, -1); }
    // Counts the call; true if it is the one to fail.
    bool fails(Fn f) { return calls[f]++ == failAt && failing == f; }
    template <class P>
    P next(const char* name)
    {
        return reinterpret_cast<P>(real.at(name));
    }
};
extern Injector g_inj;

// The session's vkGetInstanceProcAddr: hands out the injector's functions for the device calls.
VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL injectInstanceProcAddr(VkInstance inst, const char* name);

// A small BCC volume and a frame of it (sheared, 16x12) for the injected renders.
Volume faultVolume();
Frame faultFrame(const Volume& vol);

// A validated session whose every device call goes through the injector; its messages survive
// the session (leak reports arrive while the device is destroyed).
struct FaultSession
{
    std::shared_ptr<std::vector<std::string>> log = std::make_shared<std::vector<std::string>>();
    std::unique_ptr<VulkanSession> s;

    explicit FaultSession(bool stageUploads)
    {
        ContextOptions o;
        o.validation = true;
        o.getInstanceProcAddr = &injectInstanceProcAddr;
        o.messageLog = log;
        RendererOptions ro;
        ro.stageUploads = stageUploads;
        auto opened = VulkanSession::open(o, ro);
        REQUIRE_MESSAGE(opened.ok(), opened.error());
        s = std::make_unique<VulkanSession>(std::move(*opened));
    }
    void close()
    {
        s.reset();
        for (const std::string& m : *log)
            FAIL_CHECK("validation layer: " << m);
        log->clear();
    }
};

} // namespace bccray::test::faults
