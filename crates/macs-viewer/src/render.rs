//! The 3D pass: a custom wgpu renderer that egui calls back into for each view rectangle
//! (`egui_wgpu::Callback`), so the scene is depth-tested and lit inside an ordinary egui layout.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use egui_wgpu::wgpu;
use egui_wgpu::{CallbackResources, CallbackTrait, RenderState, ScreenDescriptor};
use macs::core::glam::{Mat4, Vec3};
use wgpu::util::DeviceExt as _;

use crate::camera::OrbitCamera;
use crate::scene::{Geometry, PlacedObject, Vertex};

/// Depth bits of the window's framebuffer.
pub const DEPTH_BITS: u8 = 24;

/// The multisampling of the window when `--msaa` is not given: 4 samples on a GPU, none on
/// a software renderer, where 4× MSAA costs 40 % of the frame rate at 1280 × 800
/// (BENCHMARKS.md) and the UI would drop below 10 fps while a motion synthesizes.
///
/// Asks for the adapter eframe is about to choose (the same backends and power preference,
/// `WGPU_BACKEND` and `WGPU_POWER_PREF` included). When none answers it returns 4 and leaves
/// the failure to eframe, which reports it when it opens the window.
pub fn default_msaa_samples() -> u16 {
    let setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    let options = wgpu::RequestAdapterOptions {
        power_preference: setup.power_preference,
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    };
    let instance = wgpu::Instance::new(setup.instance_descriptor);
    match pollster::block_on(instance.request_adapter(&options)) {
        Ok(adapter) if adapter.get_info().device_type == wgpu::DeviceType::Cpu => 1,
        _ => 4,
    }
}

/// Half the side of the floor grid, metres.
const GRID_HALF_M: f32 = 3.0;

/// The shaders' uniform block (see `shader.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    object_model: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    options: [f32; 4],
}

/// A GPU buffer that grows (to the next power of two) when a frame needs more.
struct GrowingBuffer {
    buffer: wgpu::Buffer,
    usage: wgpu::BufferUsages,
}

impl GrowingBuffer {
    fn new(device: &wgpu::Device, usage: wgpu::BufferUsages, label: &str) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 1 << 16,
            usage,
            mapped_at_creation: false,
        });
        Self { buffer, usage }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let needed = bytes.len() as u64;
        if needed > self.buffer.size() {
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: needed.next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            });
        }
        if needed > 0 {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

/// An object's render mesh on the GPU, with the mesh it was uploaded from, which tells whether
/// the next frame's is the same.
struct ObjectBuffer {
    mesh: Arc<[Vertex]>,
    buffer: wgpu::Buffer,
}

impl ObjectBuffer {
    /// Uploads `placed`'s mesh unless it is the one already here; keeps nothing for no object
    /// (or an empty one, which wgpu cannot bind), so a view that stops drawing one (compare mode
    /// turned off) frees its memory.
    fn update(slot: &mut Option<Self>, device: &wgpu::Device, placed: Option<&PlacedObject>) {
        let Some(placed) = placed.filter(|p| !p.mesh.is_empty()) else {
            *slot = None;
            return;
        };
        if slot
            .as_ref()
            .is_some_and(|uploaded| Arc::ptr_eq(&uploaded.mesh, &placed.mesh))
        {
            return;
        }
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("macs-viewer object"),
            contents: bytemuck::cast_slice(&placed.mesh),
            usage: wgpu::BufferUsages::VERTEX,
        });
        *slot = Some(Self {
            mesh: Arc::clone(&placed.mesh),
            buffer,
        });
    }
}

/// The buffers of one view (the main view, or the second of compare mode).
struct ViewBuffers {
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    object: Option<ObjectBuffer>,
    vertices: GrowingBuffer,
    indices: GrowingBuffer,
    lines: GrowingBuffer,
    overlay: GrowingBuffer,
    grid: GrowingBuffer,
}

/// Pipelines and per-view buffers, kept in egui_wgpu's callback resources.
pub struct SceneRenderer {
    sky: wgpu::RenderPipeline,
    grid: wgpu::RenderPipeline,
    mesh: wgpu::RenderPipeline,
    object: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    overlay: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    srgb_target: bool,
    views: Vec<ViewBuffers>,
}

/// How a pipeline treats depth and colour.
#[derive(Clone, Copy)]
struct PassKind {
    vertex_entry: &'static str,
    fragment_entry: &'static str,
    topology: wgpu::PrimitiveTopology,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
    blend: Option<wgpu::BlendState>,
    vertex_buffer: bool,
}

impl SceneRenderer {
    /// Builds the pipelines for `target_format` and `msaa_samples` (those of the window's
    /// framebuffer, which the pipelines must match) and registers the renderer with egui.
    pub fn install(render_state: &RenderState, msaa_samples: u16) {
        let renderer = Self::new(
            &render_state.device,
            render_state.target_format,
            msaa_samples,
        );
        render_state
            .renderer
            .write()
            .callback_resources
            .insert(renderer);
    }

    fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat, msaa_samples: u16) -> Self {
        let module = device.create_shader_module(wgpu::include_wgsl!("shader.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("macs-viewer globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("macs-viewer"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let build = |kind: PassKind| {
            let vertex_layout = wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
            };
            let buffers = if kind.vertex_buffer {
                vec![Some(vertex_layout)]
            } else {
                Vec::new()
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(kind.fragment_entry),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(kind.vertex_entry),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: kind.topology,
                    ..Default::default()
                },
                depth_stencil: egui_wgpu::depth_format_from_bits(DEPTH_BITS, 0).map(|format| {
                    wgpu::DepthStencilState {
                        format,
                        depth_write_enabled: Some(kind.depth_write),
                        depth_compare: Some(kind.depth_compare),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }
                }),
                multisample: wgpu::MultisampleState {
                    count: u32::from(msaa_samples),
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(kind.fragment_entry),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: target_format,
                        blend: kind.blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let opaque = PassKind {
            vertex_entry: "vs_scene",
            fragment_entry: "fs_lit",
            topology: wgpu::PrimitiveTopology::TriangleList,
            depth_write: true,
            depth_compare: wgpu::CompareFunction::Less,
            blend: None,
            vertex_buffer: true,
        };
        Self {
            sky: build(PassKind {
                vertex_entry: "vs_sky",
                fragment_entry: "fs_sky",
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Always,
                vertex_buffer: false,
                ..opaque
            }),
            grid: build(PassKind {
                fragment_entry: "fs_grid",
                depth_write: false,
                blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                ..opaque
            }),
            mesh: build(opaque),
            object: build(PassKind {
                vertex_entry: "vs_object",
                ..opaque
            }),
            lines: build(PassKind {
                fragment_entry: "fs_unlit",
                topology: wgpu::PrimitiveTopology::LineList,
                ..opaque
            }),
            overlay: build(PassKind {
                fragment_entry: "fs_unlit",
                topology: wgpu::PrimitiveTopology::LineList,
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Always,
                ..opaque
            }),
            layout,
            srgb_target: target_format.is_srgb(),
            views: Vec::new(),
        }
    }

    fn view_buffers(&mut self, device: &wgpu::Device, view: usize) -> &mut ViewBuffers {
        while self.views.len() <= view {
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("macs-viewer globals"),
                contents: bytemuck::bytes_of(&Globals::zeroed()),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("macs-viewer globals"),
                layout: &self.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                }],
            });
            let vertex = wgpu::BufferUsages::VERTEX;
            self.views.push(ViewBuffers {
                uniform,
                bind_group,
                object: None,
                vertices: GrowingBuffer::new(device, vertex, "macs-viewer vertices"),
                indices: GrowingBuffer::new(
                    device,
                    wgpu::BufferUsages::INDEX,
                    "macs-viewer indices",
                ),
                lines: GrowingBuffer::new(device, vertex, "macs-viewer lines"),
                overlay: GrowingBuffer::new(device, vertex, "macs-viewer overlay"),
                grid: GrowingBuffer::new(device, vertex, "macs-viewer grid"),
            });
        }
        &mut self.views[view]
    }
}

/// One view's frame: camera and geometry, handed to egui as a paint callback.
pub struct ViewFrame {
    view: usize,
    globals: Globals,
    geometry: Geometry,
    grid: [Vertex; 6],
}

impl ViewFrame {
    /// The frame of view number `view` (0 main, 1 compare), seen by `camera` in a rectangle of
    /// `aspect` (width / height), with the floor grid fading out around `focus`.
    pub fn new(
        view: usize,
        camera: &OrbitCamera,
        aspect: f32,
        geometry: Geometry,
        focus: Vec3,
    ) -> Self {
        let object_model = geometry.object.as_ref().map_or(Mat4::IDENTITY, |o| o.model);
        let globals = Globals {
            view_proj: camera.view_projection(aspect).to_cols_array_2d(),
            object_model: object_model.to_cols_array_2d(),
            eye: camera.eye().extend(1.0).to_array(),
            light: Vec3::new(-0.4, 0.9, -0.55)
                .normalize()
                .extend(0.0)
                .to_array(),
            options: [0.0; 4],
        };
        Self {
            view,
            globals,
            geometry,
            grid: floor_grid(focus),
        }
    }
}

/// Two triangles of floor around `focus`; the colour carries the fade centre and radius to
/// `fs_grid`.
fn floor_grid(focus: Vec3) -> [Vertex; 6] {
    let c = Vec3::new(focus.x, 0.0, focus.z);
    let corner = |x: f32, z: f32| Vertex {
        position: (c + Vec3::new(x, 0.0, z)).to_array(),
        normal: [0.0, 1.0, 0.0],
        color: [c.x, 0.0, c.z, GRID_HALF_M],
    };
    let h = GRID_HALF_M;
    [
        corner(-h, -h),
        corner(h, -h),
        corner(h, h),
        corner(-h, -h),
        corner(h, h),
        corner(-h, h),
    ]
}

impl CallbackTrait for ViewFrame {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(renderer) = resources.get_mut::<SceneRenderer>() else {
            return Vec::new();
        };
        let mut globals = self.globals;
        globals.options[0] = if renderer.srgb_target { 1.0 } else { 0.0 };
        let buffers = renderer.view_buffers(device, self.view);
        queue.write_buffer(&buffers.uniform, 0, bytemuck::bytes_of(&globals));
        let g = &self.geometry;
        ObjectBuffer::update(&mut buffers.object, device, g.object.as_ref());
        for (buffer, bytes) in [
            (&mut buffers.vertices, bytemuck::cast_slice(&g.vertices)),
            (&mut buffers.indices, bytemuck::cast_slice(&g.indices)),
            (&mut buffers.lines, bytemuck::cast_slice(&g.lines)),
            (&mut buffers.overlay, bytemuck::cast_slice(&g.overlay)),
            (&mut buffers.grid, bytemuck::cast_slice(&self.grid)),
        ] {
            buffer.write(device, queue, bytes);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(renderer) = resources.get::<SceneRenderer>() else {
            return;
        };
        let Some(buffers) = renderer.views.get(self.view) else {
            return;
        };
        let g = &self.geometry;
        pass.set_bind_group(0, &buffers.bind_group, &[]);
        pass.set_pipeline(&renderer.sky);
        pass.draw(0..3, 0..1);
        pass.set_pipeline(&renderer.grid);
        pass.set_vertex_buffer(0, buffers.grid.buffer.slice(..));
        pass.draw(0..self.grid.len() as u32, 0..1);
        if !g.indices.is_empty() {
            pass.set_pipeline(&renderer.mesh);
            pass.set_vertex_buffer(0, buffers.vertices.buffer.slice(..));
            pass.set_index_buffer(buffers.indices.buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..g.indices.len() as u32, 0, 0..1);
        }
        if let Some(object) = &buffers.object {
            pass.set_pipeline(&renderer.object);
            pass.set_vertex_buffer(0, object.buffer.slice(..));
            pass.draw(0..object.mesh.len() as u32, 0..1);
        }
        for (pipeline, buffer, count) in [
            (&renderer.lines, &buffers.lines, g.lines.len()),
            (&renderer.overlay, &buffers.overlay, g.overlay.len()),
        ] {
            if count > 0 {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, buffer.buffer.slice(..));
                pass.draw(0..count as u32, 0..1);
            }
        }
    }
}
