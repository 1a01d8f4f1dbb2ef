// <bccray/error.hpp> - errors as values. Every call that can fail returns a Result<T>: a value,
// or an Error with a code an application can branch on (device loss, out of memory, a refused
// argument), the VkResult behind it where there is one, and a one-line message. No exception
// leaves the library and nothing in it aborts.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <variant>

namespace bccray {

enum class ErrorCode
{
    invalid_argument = 1, // the call was given something it refuses (the message says what)
    unsupported,          // the device (or this build) cannot do it: a format, a limit, a missing shader
    out_of_device_memory, // VK_ERROR_OUT_OF_DEVICE_MEMORY, or no memory type can hold the buffer
    out_of_host_memory,   // VK_ERROR_OUT_OF_HOST_MEMORY, or std::bad_alloc inside the library
    device_lost,          // VK_ERROR_DEVICE_LOST: the application must recreate the device
    not_ready,            // the result is not there yet (no timed render has completed)
    io_error,             // a file could not be read or written, or its contents are malformed
    vulkan_error,         // any other VkResult error (vkResult says which)
    internal,             // an unexpected exception inside the library
};

// "invalid_argument", "device_lost", ...
constexpr const char* errorCodeName(ErrorCode c)
{
    switch (c) {
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::unsupported: return "unsupported";
    case ErrorCode::out_of_device_memory: return "out_of_device_memory";
    case ErrorCode::out_of_host_memory: return "out_of_host_memory";
    case ErrorCode::device_lost: return "device_lost";
    case ErrorCode::not_ready: return "not_ready";
    case ErrorCode::io_error: return "io_error";
    case ErrorCode::vulkan_error: return "vulkan_error";
    case ErrorCode::internal: return "internal";
    }
    return "unknown";
}

struct Error
{
    ErrorCode code = ErrorCode::invalid_argument;
    // The VkResult that caused it (a VkResult value; 0, VK_SUCCESS, where no Vulkan call failed).
    // An int so that the device-independent engine needs no Vulkan header.
    std::int32_t vkResult = 0;
    std::string message; // one line, no trailing newline
};

template <class T>
class [[nodiscard]] Result
{
public:
    Result(T value) : v_(std::move(value)) {}
    Result(Error e) : v_(std::move(e)) {}

    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }
    T& value() & { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    const T& value() const& { return std::get<0>(v_); }
    T* operator->() { return &std::get<0>(v_); }
    const T* operator->() const { return &std::get<0>(v_); }
    T& operator*() & { return std::get<0>(v_); }
    const T& operator*() const& { return std::get<0>(v_); }
    // The failure (only when !ok()).
    const Error& failure() const { return std::get<1>(v_); }
    const std::string& error() const { return failure().message; }
    ErrorCode code() const { return failure().code; }
    std::int32_t vkResult() const { return failure().vkResult; }

private:
    std::variant<T, Error> v_;
};

// Result<void>: success, or an Error.
template <>
class [[nodiscard]] Result<void>
{
public:
    Result() = default;
    Result(Error e) : error_(std::move(e)), failed_(true) {}
    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    const Error& failure() const { return error_; }
    const std::string& error() const { return error_.message; }
    ErrorCode code() const { return error_.code; }
    std::int32_t vkResult() const { return error_.vkResult; }

private:
    Error error_;
    bool failed_ = false;
};

// An invalid_argument error (the engine's checks of what it is given).
inline Error fail(std::string message)
{
    return Error{ErrorCode::invalid_argument, 0, std::move(message)};
}

inline Error fail(ErrorCode code, std::string message)
{
    return Error{code, 0, std::move(message)};
}

// The same failure with more context in front of its message: "what: message".
inline Error fail(const Error& cause, const std::string& what)
{
    return Error{cause.code, cause.vkResult, what + ": " + cause.message};
}

} // namespace bccray
