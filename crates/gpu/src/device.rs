//! Opening a headless GPU device, and what stops GPU work ([`GpuError`]).

use mirrorball_core::{NotAMatcap, Projection};
use mirrorball_scene::Mapping;
use thiserror::Error;

/// What stops GPU work.
#[derive(Debug, Error)]
pub enum GpuError {
    /// No adapter: no Vulkan or OpenGL driver that wgpu can use.
    #[error(
        "no GPU adapter found (no Vulkan or OpenGL driver wgpu can use): render on the CPU, or \
         install Mesa's software Vulkan driver lavapipe (Debian: apt-get install \
         mesa-vulkan-drivers)"
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    /// The adapter refused to open a device.
    #[error("the GPU adapter {adapter} refused to open a device: {source}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// Why.
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// A map of another projection than the one its use needs.
    #[error("{what} needs a {want} map, got a {got} map")]
    WrongProjection {
        /// What the map was given to ("sphere mapping", "the environment").
        what: &'static str,
        /// The projection it needs.
        want: Projection,
        /// The map's projection.
        got: Projection,
    },
    /// A matcap that is not a square 2D image.
    #[error("{0}")]
    NotAMatcap(#[from] NotAMatcap),
    /// A draw that reads a map which was never given.
    #[error("{user} needs {map} (none was given)")]
    MissingMap {
        /// What reads the map ("sphere mapping", "the skybox").
        user: &'static str,
        /// The map ("a sphere map", "the environment's cube map").
        map: &'static str,
    },
    /// A texture, target or dispatch outside the device's limit (over it, or of size zero).
    #[error("{what} of {size} is outside this GPU's limit of 1 to {limit}")]
    TooLarge {
        /// What was asked for ("an image", "a dynamic cube map").
        what: String,
        /// Its size, with its unit ("4096x4096 pixels", "0 texels a face").
        size: String,
        /// The device's limit in the same unit.
        limit: u32,
    },
    /// A mapping the GPU renderer does not draw (ray tracing).
    #[error("the GPU renderer draws sphere, cube, dynamic-cube, direct and matcap mapping, not {mapping}")]
    Unsupported {
        /// The mapping asked for.
        mapping: Mapping,
    },
    /// The scene's lighting for the material model could not be baked.
    #[error(transparent)]
    Lighting(mirrorball_scene::SceneError),
    /// A map the renderer would make on the CPU is empty or over the texel limit.
    #[error("{0}")]
    Size(#[from] mirrorball_core::SizeError),
    /// A sample count other than 1 or 4.
    #[error("MSAA takes 1 or 4 samples per pixel, not {0}")]
    BadSamples(u32),
    /// More passes in one frame than its camera slots hold.
    #[error("too many passes in one frame (call begin_frame for each frame)")]
    TooManyPasses,
    /// A number of per-object maps that is not the number of objects.
    #[error("{maps} maps for {objects} objects (one map per object)")]
    WrongMapCount {
        /// The maps given.
        maps: usize,
        /// The objects drawn.
        objects: usize,
    },
    /// A texture whose format cannot be read back into an image.
    #[error("cannot read back {0:?} textures (only Rgba32Float and Rgba16Float)")]
    Unreadable(wgpu::TextureFormat),
    /// The device was lost or a wait failed.
    #[error("the GPU device failed: {0}")]
    Lost(String),
    /// A window's surface could not be made, configured or drawn to.
    #[error("the window's surface failed: {0}")]
    Surface(String),
}

impl GpuError {
    /// Whether the error is about the maps, sizes or options given (a wrong projection, a map
    /// that is missing or not square, a size outside the device's limits, a sample count, a
    /// number of maps) rather than about the GPU or the program.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            GpuError::WrongProjection { .. }
                | GpuError::NotAMatcap(_)
                | GpuError::MissingMap { .. }
                | GpuError::TooLarge { .. }
                | GpuError::BadSamples(_)
                | GpuError::WrongMapCount { .. }
                | GpuError::Unsupported { .. }
                | GpuError::Size(_)
                | GpuError::Lighting(_)
        )
    }
}

/// A headless GPU device and its queue.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says of itself.
    pub info: wgpu::AdapterInfo,
    /// Whether 32-bit float textures can be filtered (otherwise maps are uploaded as 16-bit).
    pub float32_filterable: bool,
    /// The adapter the device was opened on.
    pub adapter: wgpu::Adapter,
}

impl Gpu {
    /// Opens the first adapter wgpu finds, Vulkan before OpenGL, preferring a real GPU.
    pub fn new() -> Result<Gpu, GpuError> {
        // Vulkan first; OpenGL (through EGL) only when no Vulkan adapter answers
        let mut last = None;
        let mut found = None;
        for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                ..wgpu::RequestAdapterOptions::default()
            };
            match pollster::block_on(instance.request_adapter(&options)) {
                Ok(a) => {
                    found = Some(a);
                    break;
                }
                Err(e) => last = Some(e),
            }
        }
        let adapter = match (found, last) {
            (Some(a), _) => a,
            (None, Some(e)) => return Err(GpuError::NoAdapter(e)),
            (None, None) => unreachable!("two backends were tried"),
        };
        Self::open(adapter)
    }

    /// Opens an adapter of `instance` that can present to `surface` (a window's).
    pub fn for_surface(
        instance: &wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<Gpu, GpuError> {
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(surface),
            ..wgpu::RequestAdapterOptions::default()
        };
        let adapter =
            pollster::block_on(instance.request_adapter(&options)).map_err(GpuError::NoAdapter)?;
        Self::open(adapter)
    }

    fn open(adapter: wgpu::Adapter) -> Result<Gpu, GpuError> {
        let info = adapter.get_info();
        let float32_filterable = adapter
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE);
        let features = if float32_filterable {
            wgpu::Features::FLOAT32_FILTERABLE
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("mirrorball"),
            required_features: features,
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..wgpu::DeviceDescriptor::default()
        }))
        .map_err(|source| GpuError::Device {
            adapter: info.name.clone(),
            source,
        })?;
        Ok(Gpu {
            device,
            queue,
            info,
            float32_filterable,
            adapter,
        })
    }

    /// Maps `buffer` (MAP_READ, its copies submitted), waits for the GPU and returns its bytes.
    pub fn read_back(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|e| GpuError::Lost(e.to_string()))?
            .map_err(|e| GpuError::Lost(e.to_string()))?;
        let view = buffer
            .get_mapped_range(..)
            .map_err(|e| GpuError::Lost(e.to_string()))?;
        Ok(view.to_vec())
    }

    /// Blocks until the queue's work is done; a device that is lost, or takes over two minutes,
    /// is an error rather than a hang.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(120)),
            })
            .map(|_| ())
            .map_err(|e| GpuError::Lost(e.to_string()))
    }
}
