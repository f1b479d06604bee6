/*
 * TEST-ONLY shim for wine: bcryptprimitives.dll exporting ProcessPrng.
 *
 * Rust's standard library on Windows takes its random numbers (HashMap seeds) from
 * ProcessPrng in bcryptprimitives.dll, which every Windows 10/11 has. Debian's wine 8 has no
 * bcryptprimitives.dll, so LoadLibrary of our FMU DLLs fails there with error 126
 * (ERROR_MOD_NOT_FOUND). tests/python/test_win64_wine.py builds this shim with mingw and puts
 * it next to the test harness .exe, the first folder the Windows loader searches; it forwards
 * to RtlGenRandom (SystemFunction036 in advapi32), which wine has.
 *
 * It is never shipped: the FMUs carry only their own DLL (test_win64_wine.py checks that no
 * archive holds a bcryptprimitives file). On Windows the system's DLL is used.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG n = length > 0x40000000u ? 0x40000000u : (ULONG)length;
        if (!SystemFunction036(data, n))
            return FALSE;
        data += n;
        length -= n;
    }
    return TRUE; /* ProcessPrng is documented to always return TRUE */
}
