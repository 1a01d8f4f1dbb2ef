// keep_libraries_loaded.cpp - sanitizer builds only (BCCRAY_SANITIZE): dlclose does nothing.
//
// The Vulkan loader unloads lavapipe and the validation layer when an instance is destroyed, so
// by the time LeakSanitizer reports at exit their frames in a leak's stack are "<unknown module>"
// and tests/lsan.supp, which names those libraries, cannot match them. An executable's own
// definition interposes the C library's for every shared library that calls dlclose (it is
// exported for them: CMakeLists.txt), so they stay mapped until the process ends.
extern "C" int dlclose(void*) noexcept
{
    return 0;
}
