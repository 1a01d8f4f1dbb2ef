// result.hpp - the engine's name for <bccray/error.hpp> (errors as values with a code).
#pragma once

#include <bccray/error.hpp>
