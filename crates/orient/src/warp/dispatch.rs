//! Which RGB8 kernel runs the fast spans: chosen once per process from the CPU (and
//! `ARDET_WARP_KERNEL`), then read with one atomic load per span.

use std::sync::OnceLock;

/// The kernels of the fast span (the module docs of [`crate::warp`] describe each). Every one
/// gives the same bits; they differ in speed only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum WarpKernel {
    /// One pixel at a time, every load bounds-checked (big-endian targets).
    Portable,
    /// One pixel at a time with the `wide` crate's portable vectors: NEON on `aarch64`, SSE2
    /// on `x86_64` (the kernel of little-endian targets other than `x86_64`).
    Simd,
    /// Four columns per step, the `x86_64` baseline.
    Sse2,
    /// Four columns per step, `pshufb` instead of unpacking.
    Ssse3,
    /// Eight columns per step, two per 256-bit register.
    Avx2,
}

impl WarpKernel {
    /// Every kernel, slowest first.
    pub const ALL: [WarpKernel; 5] = [
        WarpKernel::Portable,
        WarpKernel::Simd,
        WarpKernel::Sse2,
        WarpKernel::Ssse3,
        WarpKernel::Avx2,
    ];

    /// The kernel's name: `portable`, `simd`, `sse2`, `ssse3`, `avx2` (what
    /// `ARDET_WARP_KERNEL` takes).
    pub fn name(self) -> &'static str {
        match self {
            WarpKernel::Portable => "portable",
            WarpKernel::Simd => "simd",
            WarpKernel::Sse2 => "sse2",
            WarpKernel::Ssse3 => "ssse3",
            WarpKernel::Avx2 => "avx2",
        }
    }

    /// The kernel this process runs, chosen on first use: the fastest this CPU supports, except
    /// that AVX2 is passed over on the CPUs that split every 256-bit operation in two (AMD's
    /// Zen and Zen+, family 17h models 00h–2Fh, and Hygon's Dhyana, their sibling): on a Zen
    /// EPYC the AVX2 kernel executes 26 % fewer instructions than the SSSE3 one but takes 28 %
    /// longer (`scripts/compare-opencv`). The environment variable `ARDET_WARP_KERNEL` (a
    /// [`WarpKernel::name`]) asks for a kernel instead, for measurements; a kernel the CPU
    /// lacks is never run (the fastest supported one below it is), and an unknown name is
    /// ignored.
    pub fn active() -> WarpKernel {
        static ACTIVE: OnceLock<WarpKernel> = OnceLock::new();
        *ACTIVE.get_or_init(|| {
            let asked = std::env::var("ARDET_WARP_KERNEL").ok();
            choose(supported(), splits_256_bit_ops(), asked.as_deref())
        })
    }
}

/// The fastest kernel the CPU can run.
fn supported() -> WarpKernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            WarpKernel::Avx2
        } else if std::arch::is_x86_feature_detected!("ssse3") {
            WarpKernel::Ssse3
        } else {
            WarpKernel::Sse2
        }
    }
    #[cfg(all(not(target_arch = "x86_64"), target_endian = "little"))]
    return WarpKernel::Simd;
    #[cfg(all(not(target_arch = "x86_64"), target_endian = "big"))]
    return WarpKernel::Portable;
}

/// The choice of [`WarpKernel::active`], given what the CPU supports, whether it splits
/// 256-bit operations, and `ARDET_WARP_KERNEL`.
fn choose(supported: WarpKernel, splits_256: bool, asked: Option<&str>) -> WarpKernel {
    let asked = asked.and_then(|name| WarpKernel::ALL.into_iter().find(|k| k.name() == name));
    match asked {
        Some(k) => k.min(supported),
        None if supported == WarpKernel::Avx2 && splits_256 => WarpKernel::Ssse3,
        None => supported,
    }
}

/// AMD family 17h models 00h–2Fh (Zen, Zen+) and Hygon family 18h: 128-bit vector units.
fn splits_256_bit_ops() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::__cpuid;
        let v = __cpuid(0);
        let mut vendor = [0u8; 12];
        for (chunk, reg) in vendor.chunks_exact_mut(4).zip([v.ebx, v.edx, v.ecx]) {
            chunk.copy_from_slice(&reg.to_le_bytes());
        }
        if v.eax < 1 {
            return false;
        }
        let eax = __cpuid(1).eax;
        let base = (eax >> 8) & 0xF;
        let (family, model) = if base == 0xF {
            (
                base + ((eax >> 20) & 0xFF),
                ((eax >> 4) & 0xF) | ((eax >> 12) & 0xF0),
            )
        } else {
            (base, (eax >> 4) & 0xF)
        };
        match &vendor {
            b"AuthenticAMD" => family == 0x17 && model < 0x30,
            b"HygonGenuine" => family == 0x18,
            _ => false,
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use WarpKernel::*;

    #[test]
    fn the_choice_follows_the_cpu_and_the_request() {
        assert_eq!(choose(Avx2, false, None), Avx2);
        assert_eq!(choose(Avx2, true, None), Ssse3, "Zen: AVX2 passed over");
        assert_eq!(choose(Ssse3, true, None), Ssse3);
        assert_eq!(choose(Avx2, true, Some("avx2")), Avx2, "asked for");
        assert_eq!(choose(Avx2, false, Some("sse2")), Sse2);
        assert_eq!(
            choose(Ssse3, false, Some("avx2")),
            Ssse3,
            "never beyond the CPU"
        );
        assert_eq!(choose(Sse2, false, Some("portable")), Portable);
        assert_eq!(choose(Avx2, true, Some("simd")), Simd);
        assert_eq!(choose(Simd, false, None), Simd, "aarch64");
        assert_eq!(choose(Simd, false, Some("ssse3")), Simd, "aarch64");
        assert_eq!(
            choose(Avx2, false, Some("neon")),
            Avx2,
            "unknown names are ignored"
        );
        for k in WarpKernel::ALL {
            assert_eq!(choose(Avx2, false, Some(k.name())), k);
        }
    }

    #[test]
    fn the_active_kernel_is_one_the_cpu_supports() {
        assert!(WarpKernel::active() <= supported());
    }
}
