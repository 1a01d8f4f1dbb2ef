// result.hpp - errors as values: a Result<T> holds a value or a one-line reason.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace bccray {

struct Error
{
    std::string message;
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
    const std::string& error() const { return std::get<1>(v_).message; }

private:
    std::variant<T, Error> v_;
};

// Result<void>: success, or a reason.
template <>
class [[nodiscard]] Result<void>
{
public:
    Result() = default;
    Result(Error e) : error_(std::move(e.message)), failed_(true) {}
    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    const std::string& error() const { return error_; }

private:
    std::string error_;
    bool failed_ = false;
};

inline Error fail(std::string message)
{
    return Error{std::move(message)};
}

} // namespace bccray
