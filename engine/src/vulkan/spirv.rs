//! What a compiled compute shader declares, read from its SPIR-V: the descriptor bindings of
//! set 0 with their descriptor types, the push-constant block's size and the member offsets
//! of its structs. `Pipeline::compute` checks its layout against the first two, so a GLSL
//! edit that moves or retypes a binding is refused when the pipeline is made instead of
//! corrupting memory; the tests check the generated Rust structs against the last.
//!
//! Only the instructions that carry these facts are decoded (names, decorations, types,
//! constants, variables); everything else is skipped by its word count.

use std::collections::HashMap;

use ash::vk;

const MAGIC: u32 = 0x0723_0203;

// Opcodes.
const OP_NAME: u32 = 5;
const OP_MEMBER_NAME: u32 = 6;
const OP_TYPE_INT: u32 = 21;
const OP_TYPE_FLOAT: u32 = 22;
const OP_TYPE_VECTOR: u32 = 23;
const OP_TYPE_IMAGE: u32 = 25;
const OP_TYPE_SAMPLER: u32 = 26;
const OP_TYPE_SAMPLED_IMAGE: u32 = 27;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
const OP_TYPE_STRUCT: u32 = 30;
const OP_TYPE_POINTER: u32 = 32;
const OP_CONSTANT: u32 = 43;
const OP_VARIABLE: u32 = 59;
const OP_DECORATE: u32 = 71;
const OP_MEMBER_DECORATE: u32 = 72;

// Decorations.
const DEC_BUFFER_BLOCK: u32 = 3;
const DEC_ARRAY_STRIDE: u32 = 6;
const DEC_BINDING: u32 = 33;
const DEC_DESCRIPTOR_SET: u32 = 34;
const DEC_OFFSET: u32 = 35;

// Storage classes.
const SC_UNIFORM_CONSTANT: u32 = 0;
const SC_UNIFORM: u32 = 2;
const SC_PUSH_CONSTANT: u32 = 9;
const SC_STORAGE_BUFFER: u32 = 12;

const DIM_BUFFER: u32 = 5;

#[derive(Debug, Clone, PartialEq)]
enum Type {
    Scalar { bytes: u32 },
    Vector { component: u32, count: u32 },
    Image { dim: u32, sampled: u32 },
    Sampler,
    SampledImage,
    Array { element: u32, length: u32 },
    RuntimeArray { element: u32 },
    Struct { members: Vec<u32> },
    Pointer { class: u32, pointee: u32 },
}

/// One descriptor binding of set 0.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Binding {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    /// The GLSL name of the block or variable (empty if the SPIR-V has no names).
    pub name: String,
}

/// The decoded facts of one module.
#[derive(Debug, Default)]
pub struct Module {
    names: HashMap<u32, String>,
    /// Read by the layout tests only.
    #[cfg_attr(not(test), allow(dead_code))]
    member_names: HashMap<(u32, u32), String>,
    types: HashMap<u32, Type>,
    constants: HashMap<u32, u32>,
    /// (pointer type, id, storage class) of each variable.
    variables: Vec<(u32, u32, u32)>,
    set: HashMap<u32, u32>,
    binding: HashMap<u32, u32>,
    buffer_block: Vec<u32>,
    array_stride: HashMap<u32, u32>,
    offsets: HashMap<(u32, u32), u32>,
}

/// A string literal: NUL-terminated UTF-8 packed little-endian into words.
fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// The type an OpType* instruction (`op`, operands `w`; `arg` reads one) declares under
/// the result id w[0]; None for any other instruction.
fn declared_type(
    op: u32,
    w: &[u32],
    arg: &impl Fn(usize) -> Result<u32, String>,
) -> Result<Option<Type>, String> {
    Ok(Some(match op {
        OP_TYPE_INT | OP_TYPE_FLOAT => Type::Scalar { bytes: arg(1)? / 8 },
        OP_TYPE_VECTOR => Type::Vector {
            component: arg(1)?,
            count: arg(2)?,
        },
        OP_TYPE_IMAGE => Type::Image {
            dim: arg(2)?,
            sampled: arg(6)?,
        },
        OP_TYPE_SAMPLER => Type::Sampler,
        OP_TYPE_SAMPLED_IMAGE => Type::SampledImage,
        OP_TYPE_ARRAY => Type::Array {
            element: arg(1)?,
            length: arg(2)?,
        },
        OP_TYPE_RUNTIME_ARRAY => Type::RuntimeArray { element: arg(1)? },
        OP_TYPE_STRUCT => Type::Struct {
            members: w[1..].to_vec(),
        },
        OP_TYPE_POINTER => Type::Pointer {
            class: arg(1)?,
            pointee: arg(2)?,
        },
        _ => return Ok(None),
    }))
}

impl Module {
    pub fn parse(code: &[u32]) -> Result<Module, String> {
        if code.len() < 5 || code[0] != MAGIC {
            return Err("not a SPIR-V module (bad magic number)".to_owned());
        }
        let mut m = Module::default();
        let mut at = 5;
        while at < code.len() {
            let count = (code[at] >> 16) as usize;
            let op = code[at] & 0xffff;
            if count == 0 || at + count > code.len() {
                return Err(format!("truncated SPIR-V instruction at word {at}"));
            }
            let w = &code[at + 1..at + count];
            let arg = |i: usize| -> Result<u32, String> {
                w.get(i)
                    .copied()
                    .ok_or_else(|| format!("SPIR-V opcode {op} at word {at} is too short"))
            };
            match op {
                OP_NAME => {
                    m.names.insert(arg(0)?, literal_string(&w[1..]));
                }
                OP_MEMBER_NAME => {
                    m.member_names
                        .insert((arg(0)?, arg(1)?), literal_string(&w[2..]));
                }
                OP_CONSTANT => {
                    m.constants.insert(arg(1)?, arg(2)?);
                }
                OP_VARIABLE => m.variables.push((arg(0)?, arg(1)?, arg(2)?)),
                OP_DECORATE => match arg(1)? {
                    DEC_DESCRIPTOR_SET => {
                        m.set.insert(arg(0)?, arg(2)?);
                    }
                    DEC_BINDING => {
                        m.binding.insert(arg(0)?, arg(2)?);
                    }
                    DEC_BUFFER_BLOCK => m.buffer_block.push(arg(0)?),
                    DEC_ARRAY_STRIDE => {
                        m.array_stride.insert(arg(0)?, arg(2)?);
                    }
                    _ => {}
                },
                OP_MEMBER_DECORATE if arg(2)? == DEC_OFFSET => {
                    m.offsets.insert((arg(0)?, arg(1)?), arg(3)?);
                }
                _ => {
                    if let Some(t) = declared_type(op, w, &arg)? {
                        m.types.insert(arg(0)?, t);
                    }
                }
            }
            at += count;
        }
        Ok(m)
    }

    fn ty(&self, id: u32) -> Result<&Type, String> {
        self.types
            .get(&id)
            .ok_or_else(|| format!("SPIR-V type %{id} is not declared"))
    }

    fn name(&self, id: u32) -> String {
        self.names.get(&id).cloned().unwrap_or_default()
    }

    /// The pointee of a variable's pointer type.
    fn pointee(&self, pointer: u32) -> Result<u32, String> {
        match self.ty(pointer)? {
            Type::Pointer { pointee, .. } => Ok(*pointee),
            other => Err(format!("a SPIR-V variable of non-pointer type {other:?}")),
        }
    }

    /// The descriptor bindings of set 0, by binding number.
    pub fn bindings(&self) -> Result<Vec<Binding>, String> {
        let mut out = Vec::new();
        for &(pointer, id, class) in &self.variables {
            let (Some(&set), Some(&binding)) = (self.set.get(&id), self.binding.get(&id)) else {
                continue;
            };
            if set != 0 {
                return Err(format!(
                    "binding {binding} is in set {set}; the engine uses set 0"
                ));
            }
            let mut ty = self.pointee(pointer)?;
            // A descriptor array: the element's type decides the descriptor type.
            while let Type::Array { element, .. } | Type::RuntimeArray { element } = self.ty(ty)? {
                ty = *element;
            }
            let descriptor = match (class, self.ty(ty)?) {
                (SC_STORAGE_BUFFER, _) => vk::DescriptorType::STORAGE_BUFFER,
                (SC_UNIFORM, _) if self.buffer_block.contains(&ty) => {
                    vk::DescriptorType::STORAGE_BUFFER
                }
                (SC_UNIFORM, _) => vk::DescriptorType::UNIFORM_BUFFER,
                (SC_UNIFORM_CONSTANT, Type::Image { dim, sampled }) => {
                    match (*dim == DIM_BUFFER, *sampled == 2) {
                        (true, false) => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
                        (true, true) => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
                        (false, false) => vk::DescriptorType::SAMPLED_IMAGE,
                        (false, true) => vk::DescriptorType::STORAGE_IMAGE,
                    }
                }
                (SC_UNIFORM_CONSTANT, Type::Sampler) => vk::DescriptorType::SAMPLER,
                (SC_UNIFORM_CONSTANT, Type::SampledImage) => {
                    vk::DescriptorType::COMBINED_IMAGE_SAMPLER
                }
                (class, ty) => {
                    return Err(format!(
                        "binding {binding}: no descriptor type for storage class {class}, {ty:?}"
                    ))
                }
            };
            let name = match self.name(id) {
                name if name.is_empty() => self.name(ty),
                name => name,
            };
            out.push(Binding {
                binding,
                ty: descriptor,
                name,
            });
        }
        out.sort_by_key(|b| b.binding);
        Ok(out)
    }

    /// The size in bytes of the push-constant block (0 without one).
    pub fn push_constant_bytes(&self) -> Result<u32, String> {
        for &(pointer, _, class) in &self.variables {
            if class == SC_PUSH_CONSTANT {
                return self.size(self.pointee(pointer)?);
            }
        }
        Ok(0)
    }

    /// The size of a type as laid out in a block: a struct ends with its last member.
    fn size(&self, id: u32) -> Result<u32, String> {
        Ok(match self.ty(id)? {
            Type::Scalar { bytes } => *bytes,
            Type::Vector { component, count } => self.size(*component)? * count,
            Type::Array { length, .. } => {
                let stride = self.array_stride.get(&id).copied().ok_or_else(|| {
                    format!("SPIR-V array type %{id} in a block has no ArrayStride")
                })?;
                let length = self
                    .constants
                    .get(length)
                    .copied()
                    .ok_or_else(|| format!("SPIR-V array type %{id} has no constant length"))?;
                stride * length
            }
            Type::Struct { members } => {
                let mut end = 0;
                for (i, &member) in members.iter().enumerate() {
                    let offset = self.offsets.get(&(id, i as u32)).copied().ok_or_else(|| {
                        format!("member {i} of SPIR-V struct %{id} has no Offset")
                    })?;
                    end = end.max(offset + self.size(member)?);
                }
                end
            }
            other => return Err(format!("SPIR-V type {other:?} has no size in a block")),
        })
    }
}

/// What the tests compare the generated structs with.
#[cfg(test)]
impl Module {
    /// The layout of the struct GLSL names `name`: (member name, offset) in order, and its
    /// size. None when no laid-out struct of that name is in the module.
    pub fn struct_layout(&self, name: &str) -> Option<(Vec<(String, u32)>, u32)> {
        self.types.iter().find_map(|(&id, ty)| {
            let Type::Struct { members } = ty else {
                return None;
            };
            if self.names.get(&id).map(String::as_str) != Some(name) {
                return None;
            }
            let offsets = (0..members.len() as u32)
                .map(|i| {
                    let member = self.member_names.get(&(id, i)).cloned().unwrap_or_default();
                    Some((member, *self.offsets.get(&(id, i))?))
                })
                .collect::<Option<Vec<_>>>()?;
            Some((offsets, self.size(id).ok()?))
        })
    }

    /// The ArrayStride of the runtime arrays whose element is the struct GLSL names `name`
    /// (one per buffer that holds such an array).
    pub fn runtime_array_strides(&self, name: &str) -> Vec<u32> {
        let mut strides: Vec<u32> = self
            .types
            .iter()
            .filter_map(|(&id, ty)| match ty {
                Type::RuntimeArray { element } if self.name(*element) == name => {
                    self.array_stride.get(&id).copied()
                }
                _ => None,
            })
            .collect();
        strides.sort_unstable();
        strides
    }
}

/// Checks a pipeline layout (set-0 bindings with their descriptor types, push-constant
/// bytes) against the shader's own. The error names the first binding that differs.
pub fn check_layout(
    code: &[u32],
    bindings: &[(u32, vk::DescriptorType)],
    push_bytes: u32,
) -> Result<(), String> {
    let module = Module::parse(code)?;
    let shader = module.bindings()?;
    for b in &shader {
        match bindings.iter().find(|&&(index, _)| index == b.binding) {
            None => {
                return Err(format!(
                    "the shader's binding {} ({}, {:?}) is not in the pipeline layout",
                    b.binding, b.name, b.ty
                ))
            }
            Some(&(_, ty)) if ty != b.ty => {
                return Err(format!(
                    "binding {} ({}) is {:?} in the shader but {ty:?} in the pipeline layout",
                    b.binding, b.name, b.ty
                ))
            }
            Some(_) => {}
        }
    }
    if let Some(&(index, ty)) = bindings
        .iter()
        .find(|&&(index, _)| !shader.iter().any(|b| b.binding == index))
    {
        return Err(format!(
            "the pipeline layout's binding {index} ({ty:?}) is not in the shader"
        ));
    }
    let shader_push = module.push_constant_bytes()?;
    if shader_push != push_bytes {
        return Err(format!(
            "the shader's push constants are {shader_push} bytes but the pipeline layout's \
             are {push_bytes}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::mem::{offset_of, size_of};

    use super::*;
    use crate::accel::PICK;
    use crate::bvh::gpu::{BvhDispatch, BVH_BINDING_HITS};
    use crate::gpu_types::{Hit, Ray, View};

    const PUSH_CONSTANT_BYTES: u32 = PICK.push_bytes;

    fn pick_spirv() -> Vec<u32> {
        PICK.words().unwrap()
    }

    /// The pick pipeline's bindings in binding order (index = binding number).
    fn pick_bindings() -> Vec<(u32, vk::DescriptorType)> {
        let mut b = [&PICK.batch.layout()[..], PICK.data].concat();
        b.sort_by_key(|&(binding, _)| binding);
        b
    }

    #[test]
    fn the_pick_pipeline_layout_is_the_shaders() {
        check_layout(&pick_spirv(), &pick_bindings(), PUSH_CONSTANT_BYTES).unwrap();
    }

    #[test]
    fn reads_the_pick_shaders_bindings() {
        let module = Module::parse(&pick_spirv()).unwrap();
        let found: Vec<_> = module
            .bindings()
            .unwrap()
            .into_iter()
            .map(|b| b.ty)
            .collect();
        let (ubo, texel, ssbo) = (
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        );
        assert_eq!(found, [ubo, texel, texel, ssbo, ssbo, ssbo]);
        assert_eq!(
            module.push_constant_bytes().unwrap(),
            size_of::<BvhDispatch>() as u32
        );
    }

    #[test]
    fn a_retyped_binding_is_refused_by_name() {
        let mut bindings = pick_bindings();
        bindings[BVH_BINDING_HITS as usize].1 = vk::DescriptorType::UNIFORM_BUFFER;
        let err = check_layout(&pick_spirv(), &bindings, PUSH_CONSTANT_BYTES).unwrap_err();
        assert_eq!(
            err,
            "binding 5 (Hits) is STORAGE_BUFFER in the shader but UNIFORM_BUFFER in the \
             pipeline layout"
        );
    }

    #[test]
    fn a_moved_or_missing_binding_is_refused() {
        let code = pick_spirv();
        let mut moved = pick_bindings();
        moved[BVH_BINDING_HITS as usize].0 = 7;
        let err = check_layout(&code, &moved, PUSH_CONSTANT_BYTES).unwrap_err();
        assert!(err.contains("binding 5 (Hits"), "{err}");
        let extra = [
            pick_bindings().as_slice(),
            &[(9, vk::DescriptorType::STORAGE_BUFFER)],
        ]
        .concat();
        let err = check_layout(&code, &extra, PUSH_CONSTANT_BYTES).unwrap_err();
        assert!(err.contains("binding 9"), "{err}");
    }

    #[test]
    fn a_push_constant_size_mismatch_is_refused() {
        let err = check_layout(&pick_spirv(), &pick_bindings(), 16).unwrap_err();
        assert!(err.contains("push constants are 96 bytes"), "{err}");
    }

    #[test]
    fn garbage_is_not_spirv() {
        assert!(Module::parse(&[1, 2, 3, 4, 5]).is_err());
        assert!(Module::parse(&[MAGIC, 0, 0, 0, 0, 5 << 16]).is_err());
    }

    /// The generated struct has the GLSL layout: the same members at the same offsets
    /// (std140 for View, std430 for the rest) and the same size.
    macro_rules! assert_glsl_layout {
        ($module:expr, $ty:ident { $($field:ident),+ $(,)? }) => {{
            let (members, size) = $module
                .struct_layout(stringify!($ty))
                .unwrap_or_else(|| panic!("no struct {} in the shader", stringify!($ty)));
            let rust = [$((stringify!($field).to_owned(), offset_of!($ty, $field) as u32)),+];
            assert_eq!(members, rust, "{} members and offsets", stringify!($ty));
            assert_eq!(size as usize, size_of::<$ty>(), "{} size", stringify!($ty));
        }};
    }

    #[test]
    fn the_generated_structs_have_the_shaders_layout() {
        let m = Module::parse(&pick_spirv()).unwrap();
        assert_glsl_layout!(
            m,
            View {
                eye,
                x,
                y,
                z,
                frustum,
                depth,
                size
            }
        );
        assert_glsl_layout!(m, Ray { origin, direction });
        assert_glsl_layout!(m, Hit { t, prim, a, b });
        assert_eq!(m.runtime_array_strides("Ray"), [size_of::<Ray>() as u32]);
        assert_eq!(m.runtime_array_strides("Hit"), [size_of::<Hit>() as u32]);
        assert_glsl_layout!(
            m,
            BvhDispatch {
                mode,
                count,
                first,
                first_row,
                tiles_x,
                brute,
                tri_begin,
                tri_end,
                init,
                tri_base,
                max_iterations,
                scene_extent,
                root_amp,
                scene_lo_x,
                scene_lo_y,
                scene_lo_z,
                scene_hi_x,
                scene_hi_y,
                scene_hi_z,
                query,
                slots,
                bin_shift_x,
                bin_shift_y,
                instance,
            }
        );
    }
}
