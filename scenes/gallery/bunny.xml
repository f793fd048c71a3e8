<!-- Gallery, after the paper's fig. 7 (BUNNY): a glass bunny under a spot light casts a shadow
     and a refractive caustic onto the floor. bunny.edits.json links each to its own path proxy:
     the shadow is displaced, rotated and enlarged to fall over the bunny's face, and the caustic
     is moved, squished and rotated. The bunny is from the Stanford 3D Scanning Repository
     (../meshes/README.md).
     Render: pathspace render scenes/gallery/bunny.xml -o bunny.png -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="480"/>
    <default name="height" value="360"/>
    <default name="max_depth" value="12"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0.4, 1.5, 3.6" target="0.1, 0.35, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="paper"><rgb name="reflectance" value="0.70, 0.68, 0.64"/></bsdf>
    <bsdf type="diffuse" id="backdrop"><rgb name="reflectance" value="0.35, 0.42, 0.55"/></bsdf>
    <bsdf type="dielectric" id="glass"><float name="int_ior" value="1.5"/></bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2.5" y="2.5"/><rotate x="1" angle="-90"/></transform>
        <ref id="paper"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="2.5" y="1.5"/><translate y="1.5" z="-1.5"/></transform>
        <ref id="backdrop"/>
    </shape>

    <!-- Stanford bunny, base on the floor, about 0.93 m tall, facing the camera's right. -->
    <shape type="obj" id="glass_bunny">
        <string name="filename" value="../meshes/stanford-bunny.obj"/>
        <transform name="to_world">
            <translate x="0.0168" y="-0.033" z="0.0015"/>
            <scale value="6"/>
            <rotate y="1" angle="10"/>
            <translate x="-0.2" z="-0.2"/>
        </transform>
        <ref id="glass"/>
    </shape>

    <emitter type="spot" id="key_spot">
        <transform name="to_world"><lookat origin="-1.2, 2.4, 1.4" target="0.3, 0.0, -0.5" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="36, 33, 29"/>
        <float name="cutoff_angle" value="28"/>
        <float name="beam_width" value="20"/>
    </emitter>

    <shape type="rectangle" id="fill_light">
        <transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/><translate x="1.2" y="3.0" z="1.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="2.0, 2.2, 2.6"/></emitter>
    </shape>
</scene>
