// registry.hpp - the ownership registry: every buffer, memory, view, pool and query pool made for
// a volume, frame or probe (its id), until it is destroyed. Destroying twice is harmless (a stale
// handle is not the owner's any more), and the renderer's destructor releases what is left.
#pragma once

#include <cstdint>
#include <map>
#include <utility>

#include <vulkan/vulkan.h>

namespace bccray {

struct Device;

class Registry
{
public:
    template <class T>
    void own(std::uint64_t owner, VkObjectType type, T handle)
    {
        if (handle != VK_NULL_HANDLE)
            owned_[{type, reinterpret_cast<std::uint64_t>(handle)}] = owner;
    }
    // False: not (or no longer) the owner's. A stale copy of a handle whose value the driver has
    // since given to another object does not match that object's owner.
    template <class T>
    bool disown(std::uint64_t owner, VkObjectType type, T handle)
    {
        if (handle == VK_NULL_HANDLE)
            return false;
        auto it = owned_.find({type, reinterpret_cast<std::uint64_t>(handle)});
        if (it == owned_.end() || it->second != owner)
            return false;
        owned_.erase(it);
        return true;
    }
    // Destroys every handle still owned: views before their buffers, buffers before their memory.
    void releaseAll(const Device& d);
    std::size_t size() const { return owned_.size(); }

private:
    std::map<std::pair<VkObjectType, std::uint64_t>, std::uint64_t> owned_; // (type, handle) -> owner id
};

} // namespace bccray
