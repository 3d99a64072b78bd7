/*
 * A stand-in for Windows's bcryptprimitives.dll, for running the Windows
 * binaries under Wine 8.0 in the tests only; it is never packed.
 *
 * Rust's standard library draws its random numbers (the keys of HashMap)
 * from ProcessPrng, which Windows 10 and later export from
 * bcryptprimitives.dll. Wine 8.0 has no such DLL, so neither the FMU's DLL
 * nor the test driver would load. This one exports ProcessPrng and fills the
 * buffer from RtlGenRandom (advapi32's SystemFunction036), which Wine has.
 */
#include <windows.h>
#include <ntsecapi.h>

BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size)
{
    while (size > 0) {
        ULONG chunk = size > 0x40000000 ? 0x40000000 : (ULONG)size;
        if (!RtlGenRandom(data, chunk)) {
            return FALSE;
        }
        data += chunk;
        size -= chunk;
    }
    return TRUE;
}
