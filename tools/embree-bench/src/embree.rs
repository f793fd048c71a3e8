//! Minimal hand-written FFI to Embree 3 (libembree3, checked against the 3.13.5 headers in
//! /usr/include/embree3) and a safe wrapper: a device, a scene with one triangle-mesh geometry
//! per mesh, and single-ray / stream closest-hit and occlusion queries.
//!
//! Layouts follow rtcore_config.h of that build: `RTC_MAX_INSTANCE_LEVEL_COUNT` = 1 and
//! `RTC_MIN_WIDTH` = 0, so `RTCHit::instID` has one entry and `RTCIntersectContext` has neither
//! `instStackSize` nor `minWidthDistanceFactor`. The size and alignment assertions below fail
//! the build if the structs drift from the C ones.

use pathspace_math::{Ray, Vec3};
use pathspace_scene::TriangleMesh;
use std::ffi::{CStr, CString, c_char, c_uint, c_void};
use std::marker::PhantomData;
use std::ptr::NonNull;

/// `RTC_INVALID_GEOMETRY_ID` ((unsigned int)-1).
pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;

mod sys {
    use std::ffi::{c_char, c_uint, c_void};

    pub type RTCDevice = *mut c_void;
    pub type RTCScene = *mut c_void;
    pub type RTCGeometry = *mut c_void;

    // Enums are C `enum`s: `int`-sized on x86-64 / aarch64 Linux. Passed as u32.
    pub const RTC_GEOMETRY_TYPE_TRIANGLE: u32 = 0;
    pub const RTC_BUFFER_TYPE_INDEX: u32 = 0;
    pub const RTC_BUFFER_TYPE_VERTEX: u32 = 1;
    pub const RTC_FORMAT_UINT3: u32 = 0x5003;
    pub const RTC_FORMAT_FLOAT3: u32 = 0x9003;
    pub const RTC_BUILD_QUALITY_MEDIUM: u32 = 1;
    pub const RTC_BUILD_QUALITY_HIGH: u32 = 2;
    pub const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: u32 = 0;
    pub const RTC_INTERSECT_CONTEXT_FLAG_COHERENT: u32 = 1;
    pub const RTC_DEVICE_PROPERTY_VERSION: u32 = 0;
    pub const RTC_DEVICE_PROPERTY_RAY_STREAM_SUPPORTED: u32 = 35;

    /// `struct RTC_ALIGN(16) RTCRay` (rtcore_ray.h).
    #[repr(C, align(16))]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct RTCRay {
        pub org_x: f32,
        pub org_y: f32,
        pub org_z: f32,
        pub tnear: f32,
        pub dir_x: f32,
        pub dir_y: f32,
        pub dir_z: f32,
        pub time: f32,
        pub tfar: f32,
        pub mask: c_uint,
        pub id: c_uint,
        pub flags: c_uint,
    }

    /// `struct RTC_ALIGN(16) RTCHit` (rtcore_ray.h), with `RTC_MAX_INSTANCE_LEVEL_COUNT` = 1.
    #[repr(C, align(16))]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct RTCHit {
        pub ng_x: f32,
        pub ng_y: f32,
        pub ng_z: f32,
        pub u: f32,
        pub v: f32,
        pub prim_id: c_uint,
        pub geom_id: c_uint,
        pub inst_id: [c_uint; 1],
    }

    /// `struct RTCRayHit` (16-byte aligned through its members).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct RTCRayHit {
        pub ray: RTCRay,
        pub hit: RTCHit,
    }

    /// `RTCFilterFunctionN`; never set here (always null).
    pub type RTCFilterFunctionN = Option<unsafe extern "C" fn(args: *const c_void)>;

    /// `struct RTCIntersectContext` (rtcore_common.h) for `RTC_MAX_INSTANCE_LEVEL_COUNT` = 1 and
    /// `RTC_MIN_WIDTH` = 0.
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct RTCIntersectContext {
        pub flags: u32,
        pub filter: RTCFilterFunctionN,
        pub inst_id: [c_uint; 1],
    }

    pub type RTCErrorFunction =
        Option<unsafe extern "C" fn(user: *mut c_void, code: u32, msg: *const c_char)>;

    const _: () = {
        assert!(size_of::<RTCRay>() == 48 && align_of::<RTCRay>() == 16);
        assert!(size_of::<RTCHit>() == 32 && align_of::<RTCHit>() == 16);
        assert!(size_of::<RTCRayHit>() == 80 && align_of::<RTCRayHit>() == 16);
        assert!(size_of::<RTCIntersectContext>() == 24);
        assert!(std::mem::offset_of!(RTCRay, tfar) == 32);
        assert!(std::mem::offset_of!(RTCHit, geom_id) == 24);
        assert!(std::mem::offset_of!(RTCIntersectContext, filter) == 8);
        assert!(std::mem::offset_of!(RTCIntersectContext, inst_id) == 16);
    };

    #[link(name = "embree3")]
    unsafe extern "C" {
        pub fn rtcNewDevice(config: *const c_char) -> RTCDevice;
        pub fn rtcReleaseDevice(device: RTCDevice);
        pub fn rtcGetDeviceError(device: RTCDevice) -> u32;
        pub fn rtcGetDeviceProperty(device: RTCDevice, prop: u32) -> isize;
        pub fn rtcSetDeviceErrorFunction(
            device: RTCDevice,
            error: RTCErrorFunction,
            user: *mut c_void,
        );

        pub fn rtcNewScene(device: RTCDevice) -> RTCScene;
        pub fn rtcReleaseScene(scene: RTCScene);
        pub fn rtcSetSceneBuildQuality(scene: RTCScene, quality: u32);
        pub fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> c_uint;
        pub fn rtcCommitScene(scene: RTCScene);

        pub fn rtcNewGeometry(device: RTCDevice, kind: u32) -> RTCGeometry;
        pub fn rtcReleaseGeometry(geometry: RTCGeometry);
        pub fn rtcSetGeometryBuildQuality(geometry: RTCGeometry, quality: u32);
        pub fn rtcSetNewGeometryBuffer(
            geometry: RTCGeometry,
            kind: u32,
            slot: c_uint,
            format: u32,
            byte_stride: usize,
            item_count: usize,
        ) -> *mut c_void;
        pub fn rtcCommitGeometry(geometry: RTCGeometry);

        pub fn rtcIntersect1(
            scene: RTCScene,
            context: *mut RTCIntersectContext,
            rayhit: *mut RTCRayHit,
        );
        pub fn rtcOccluded1(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay);
        pub fn rtcIntersect1M(
            scene: RTCScene,
            context: *mut RTCIntersectContext,
            rayhit: *mut RTCRayHit,
            m: c_uint,
            byte_stride: usize,
        );
        pub fn rtcOccluded1M(
            scene: RTCScene,
            context: *mut RTCIntersectContext,
            ray: *mut RTCRay,
            m: c_uint,
            byte_stride: usize,
        );
    }
}

pub use sys::{RTCRay, RTCRayHit};

/// What `rtcInitIntersectContext` (an inline function in rtcore_common.h, so not in the
/// library) does, with the coherence hint chosen by the caller.
#[inline(always)]
fn context(coherent: bool) -> sys::RTCIntersectContext {
    sys::RTCIntersectContext {
        flags: if coherent {
            sys::RTC_INTERSECT_CONTEXT_FLAG_COHERENT
        } else {
            sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
        },
        filter: None,
        inst_id: [RTC_INVALID_GEOMETRY_ID],
    }
}

/// An Embree ray for `ray`: t in [0, ray.t_max], all mask bits, no motion blur.
#[inline(always)]
pub fn to_rtc_ray(ray: &Ray, id: u32) -> RTCRay {
    RTCRay {
        org_x: ray.o.x,
        org_y: ray.o.y,
        org_z: ray.o.z,
        tnear: 0.0,
        dir_x: ray.d.x,
        dir_y: ray.d.y,
        dir_z: ray.d.z,
        time: 0.0,
        tfar: ray.t_max,
        mask: u32::MAX,
        id,
        flags: 0,
    }
}

/// An Embree ray/hit record for `ray`, with no hit yet.
#[inline(always)]
pub fn to_rtc_rayhit(ray: &Ray, id: u32) -> RTCRayHit {
    RTCRayHit {
        ray: to_rtc_ray(ray, id),
        hit: sys::RTCHit {
            geom_id: RTC_INVALID_GEOMETRY_ID,
            prim_id: RTC_INVALID_GEOMETRY_ID,
            inst_id: [RTC_INVALID_GEOMETRY_ID],
            ..Default::default()
        },
    }
}

/// The closest hit Embree found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmbreeHit {
    /// Ray parameter.
    pub t: f32,
    /// Geometry id (the index of the mesh in the slice given to [`Scene::new`]).
    pub geom: u32,
    /// Triangle index in that mesh.
    pub prim: u32,
    /// Barycentric coordinates (u, v) of vertices 1 and 2.
    pub uv: (f32, f32),
    /// Unnormalised geometric normal, as Embree reports it.
    pub ng: Vec3,
}

/// Read the result of an intersect query.
#[inline(always)]
pub fn rayhit_result(rh: &RTCRayHit) -> Option<EmbreeHit> {
    (rh.hit.geom_id != RTC_INVALID_GEOMETRY_ID).then(|| EmbreeHit {
        t: rh.ray.tfar,
        geom: rh.hit.geom_id,
        prim: rh.hit.prim_id,
        uv: (rh.hit.u, rh.hit.v),
        ng: Vec3::new(rh.hit.ng_x, rh.hit.ng_y, rh.hit.ng_z),
    })
}

/// Read the result of an occlusion query: Embree sets `tfar` to -inf when something blocks.
#[inline(always)]
pub fn ray_occluded(r: &RTCRay) -> bool {
    r.tfar == f32::NEG_INFINITY
}

/// Prints Embree's error messages (they also stay readable through `rtcGetDeviceError`).
unsafe extern "C" fn on_error(_user: *mut c_void, code: u32, msg: *const c_char) {
    let text = if msg.is_null() {
        "(no message)".into()
    } else {
        // SAFETY: Embree passes a NUL-terminated C string that lives for the callback's duration.
        unsafe { CStr::from_ptr(msg) }.to_string_lossy()
    };
    eprintln!("embree error {code}: {text}");
}

/// An Embree device (`RTCDevice`); released on drop, after every scene borrowed from it.
pub struct Device {
    raw: NonNull<c_void>,
}

impl Device {
    /// A device with Embree's `config` string (for example `"threads=1"`).
    pub fn new(config: &str) -> Result<Self, String> {
        let config = CString::new(config).map_err(|e| e.to_string())?;
        // SAFETY: `config` is a valid NUL-terminated string that outlives the call; Embree copies
        // what it needs. A null result is handled below.
        let raw = unsafe { sys::rtcNewDevice(config.as_ptr()) };
        let raw = NonNull::new(raw).ok_or("rtcNewDevice failed (unsupported CPU?)")?;
        // SAFETY: `raw` is a live device; `on_error` matches RTCErrorFunction's C signature and
        // ignores its (null) user pointer.
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw.as_ptr(), Some(on_error), std::ptr::null_mut())
        };
        Ok(Self { raw })
    }

    /// Fail if the device recorded an error since the last check.
    fn check(&self, what: &str) -> Result<(), String> {
        // SAFETY: `self.raw` is a live device for as long as `self` exists.
        match unsafe { sys::rtcGetDeviceError(self.raw.as_ptr()) } {
            0 => Ok(()),
            code => Err(format!("{what}: Embree error code {code}")),
        }
    }

    /// Embree's version as a number (31305 for 3.13.5).
    pub fn version(&self) -> isize {
        // SAFETY: a property query on a live device; no pointers are involved.
        unsafe { sys::rtcGetDeviceProperty(self.raw.as_ptr(), sys::RTC_DEVICE_PROPERTY_VERSION) }
    }

    /// Whether this build of Embree has the ray-stream API (`rtcIntersect1M` etc.).
    pub fn streams_supported(&self) -> bool {
        // SAFETY: as in `version`.
        unsafe {
            sys::rtcGetDeviceProperty(
                self.raw.as_ptr(),
                sys::RTC_DEVICE_PROPERTY_RAY_STREAM_SUPPORTED,
            ) != 0
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: we own one reference to the device; scenes borrow `self` (see `Scene`), so
        // none outlives this call through the safe API.
        unsafe { sys::rtcReleaseDevice(self.raw.as_ptr()) }
    }
}

/// Embree's BVH build quality for a scene and its geometries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// Embree's default (`RTC_BUILD_QUALITY_MEDIUM`): binned SAH.
    Default,
    /// `RTC_BUILD_QUALITY_HIGH`: SAH with spatial splits.
    High,
}

/// A committed Embree scene (`RTCScene`) with one triangle geometry per mesh; geometry id i is
/// `meshes[i]`. Queries take `&self`: Embree allows concurrent queries on a committed scene.
pub struct Scene<'d> {
    raw: NonNull<c_void>,
    _device: PhantomData<&'d Device>,
}

impl<'d> Scene<'d> {
    /// Copy `meshes` (world space) into Embree and build its BVH.
    pub fn new(
        device: &'d Device,
        meshes: &[&TriangleMesh],
        quality: Quality,
    ) -> Result<Self, String> {
        let q = match quality {
            Quality::Default => sys::RTC_BUILD_QUALITY_MEDIUM,
            Quality::High => sys::RTC_BUILD_QUALITY_HIGH,
        };
        // SAFETY: `device` is live (borrowed for 'd). A null result is handled below.
        let raw = unsafe { sys::rtcNewScene(device.raw.as_ptr()) };
        let raw = NonNull::new(raw).ok_or("rtcNewScene failed")?;
        // Owning `raw` now: on any early return the Drop impl releases it.
        let scene = Self {
            raw,
            _device: PhantomData,
        };
        // SAFETY: `raw` is a live scene; the quality is a valid RTCBuildQuality value.
        unsafe { sys::rtcSetSceneBuildQuality(raw.as_ptr(), q) };
        for (i, mesh) in meshes.iter().enumerate() {
            let geometry = Geometry::triangles(device, mesh, q)?;
            // SAFETY: both handles are live and from the same device. The scene takes its own
            // reference to the geometry, and `geometry` releases ours when dropped.
            let id = unsafe { sys::rtcAttachGeometry(raw.as_ptr(), geometry.0.as_ptr()) };
            device.check("rtcAttachGeometry")?;
            if id != i as u32 {
                return Err(format!("geometry {i} got id {id}"));
            }
        }
        // SAFETY: a live scene whose geometries are all committed.
        unsafe { sys::rtcCommitScene(raw.as_ptr()) };
        device.check("rtcCommitScene")?;
        Ok(scene)
    }

    /// Closest hit along `ray` in (0, t_max) (`rtcIntersect1`).
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<EmbreeHit> {
        let mut ctx = context(false);
        let mut rh = to_rtc_rayhit(ray, 0);
        // SAFETY: the scene is committed and live; `ctx` and `rh` are valid, properly aligned
        // (RTCRayHit is 16-byte aligned by its type) locals that Embree may write during the call.
        unsafe { sys::rtcIntersect1(self.raw.as_ptr(), &mut ctx, &mut rh) };
        rayhit_result(&rh)
    }

    /// Whether anything blocks `ray` before t_max (`rtcOccluded1`).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let mut ctx = context(false);
        let mut r = to_rtc_ray(ray, 0);
        // SAFETY: as in `intersect`; RTCRay is 16-byte aligned by its type.
        unsafe { sys::rtcOccluded1(self.raw.as_ptr(), &mut ctx, &mut r) };
        ray_occluded(&r)
    }

    /// Closest hits for a stream of ray/hit records in place (`rtcIntersect1M`).
    pub fn intersect_stream(&self, rays: &mut [RTCRayHit], coherent: bool) {
        let mut ctx = context(coherent);
        for chunk in rays.chunks_mut(c_uint::MAX as usize) {
            // SAFETY: `chunk` is a live, exclusively borrowed, contiguous array of `chunk.len()`
            // 16-byte aligned RTCRayHit records with stride size_of::<RTCRayHit>(), which is what
            // Embree reads and writes; the count fits in c_uint by the chunking.
            unsafe {
                sys::rtcIntersect1M(
                    self.raw.as_ptr(),
                    &mut ctx,
                    chunk.as_mut_ptr(),
                    chunk.len() as c_uint,
                    size_of::<RTCRayHit>(),
                )
            };
        }
    }

    /// Occlusion for a stream of rays in place (`rtcOccluded1M`); see [`ray_occluded`].
    pub fn occluded_stream(&self, rays: &mut [RTCRay], coherent: bool) {
        let mut ctx = context(coherent);
        for chunk in rays.chunks_mut(c_uint::MAX as usize) {
            // SAFETY: as in `intersect_stream`, for RTCRay records.
            unsafe {
                sys::rtcOccluded1M(
                    self.raw.as_ptr(),
                    &mut ctx,
                    chunk.as_mut_ptr(),
                    chunk.len() as c_uint,
                    size_of::<RTCRay>(),
                )
            };
        }
    }
}

impl Drop for Scene<'_> {
    fn drop(&mut self) {
        // SAFETY: we own one reference to the scene and no query can be running (they borrow
        // `self`); the device outlives it by the 'd borrow.
        unsafe { sys::rtcReleaseScene(self.raw.as_ptr()) }
    }
}

/// One reference to an `RTCGeometry`, released on drop.
struct Geometry(NonNull<c_void>);

impl Geometry {
    /// A committed triangle geometry holding a copy of `mesh`.
    fn triangles(device: &Device, mesh: &TriangleMesh, quality: u32) -> Result<Self, String> {
        let (nv, nt) = (mesh.positions.len(), mesh.indices.len());
        if u32::try_from(nv).is_err() || u32::try_from(nt).is_err() {
            return Err("mesh too large for 32-bit Embree indices".into());
        }
        if let Some(bad) = mesh.indices.iter().flatten().find(|&&i| i as usize >= nv) {
            return Err(format!("vertex index {bad} out of range ({nv} vertices)"));
        }
        // SAFETY: `device` is live; the type is a valid RTCGeometryType. Null is handled below.
        let raw =
            unsafe { sys::rtcNewGeometry(device.raw.as_ptr(), sys::RTC_GEOMETRY_TYPE_TRIANGLE) };
        let g = Geometry(NonNull::new(raw).ok_or("rtcNewGeometry failed")?);
        // SAFETY: a live geometry; Embree allocates a buffer of `nv` items of 12 bytes (plus the
        // padding its SIMD loads need) and returns it, or null on error.
        let vb = unsafe {
            sys::rtcSetNewGeometryBuffer(
                raw,
                sys::RTC_BUFFER_TYPE_VERTEX,
                0,
                sys::RTC_FORMAT_FLOAT3,
                12,
                nv,
            )
        } as *mut f32;
        device.check("vertex buffer")?;
        if vb.is_null() && nv > 0 {
            return Err("rtcSetNewGeometryBuffer (vertices) returned null".into());
        }
        if nv > 0 {
            // SAFETY: `vb` is non-null and points to at least 3·nv f32s that the geometry owns and
            // nothing else accesses until commit; Embree returns memory aligned for f32 (16
            // bytes). The slice does not outlive this block.
            let v = unsafe { std::slice::from_raw_parts_mut(vb, 3 * nv) };
            for (dst, p) in v.chunks_exact_mut(3).zip(&mesh.positions) {
                dst.copy_from_slice(&[p.x, p.y, p.z]);
            }
        }
        // SAFETY: as for the vertex buffer, with `nt` items of three u32s.
        let ib = unsafe {
            sys::rtcSetNewGeometryBuffer(
                raw,
                sys::RTC_BUFFER_TYPE_INDEX,
                0,
                sys::RTC_FORMAT_UINT3,
                12,
                nt,
            )
        } as *mut u32;
        device.check("index buffer")?;
        if ib.is_null() && nt > 0 {
            return Err("rtcSetNewGeometryBuffer (indices) returned null".into());
        }
        if nt > 0 {
            // SAFETY: as for the vertex buffer: 3·nt u32s owned by the geometry, not aliased.
            let ix = unsafe { std::slice::from_raw_parts_mut(ib, 3 * nt) };
            for (dst, t) in ix.chunks_exact_mut(3).zip(&mesh.indices) {
                dst.copy_from_slice(t);
            }
        }
        // SAFETY: a live geometry whose buffers are filled; the indices were checked in range
        // above, so Embree never reads past the vertex buffer.
        unsafe {
            sys::rtcSetGeometryBuildQuality(raw, quality);
            sys::rtcCommitGeometry(raw);
        }
        device.check("rtcCommitGeometry")?;
        Ok(g)
    }
}

impl Drop for Geometry {
    fn drop(&mut self) {
        // SAFETY: we own one reference; a scene it is attached to holds its own.
        unsafe { sys::rtcReleaseGeometry(self.0.as_ptr()) }
    }
}
