<!-- A diffuse ball on a diffuse disk under a sun-like lat-long environment (sky-sun.exr: a
     dim sky, a darker ground half and a small bright sun). Rendered by Mitsuba 3.9.1 for
     envmap-sun.ref*.exr (tools/mitsuba/render_issue16_refs.py). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 4" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="disk" id="ground">
        <transform name="to_world"><scale value="1.5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    <shape type="sphere" id="ball">
        <point name="center" x="0" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
    </shape>
    <emitter type="envmap" id="sky">
        <string name="filename" value="sky-sun.exr"/>
        <transform name="to_world"><rotate y="1" angle="30"/></transform>
    </emitter>
</scene>
