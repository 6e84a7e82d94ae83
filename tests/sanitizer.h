#pragma once
// WTS_UNDER_ASAN is 1 when the test is built with AddressSanitizer (GCC says so with __SANITIZE_ADDRESS__,
// clang with __has_feature): ASan owns malloc, so the tests that count allocations by replacing it step
// aside.
#if defined(__SANITIZE_ADDRESS__)
#define WTS_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define WTS_UNDER_ASAN 1
#endif
#endif
#ifndef WTS_UNDER_ASAN
#define WTS_UNDER_ASAN 0
#endif
