<!-- Three principled spheres (a rough gold-like metal, a rough glass, a tinted clear-coated
     dielectric) on a principled floor under sky-sun.exr. Rendered by Mitsuba 3.9.1 for
     principled.ref*.exr (tools/mitsuba/render_issue16_refs.py). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 5" target="0, 0.45, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="disk" id="ground">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="principled">
            <rgb name="base_color" value="0.5, 0.5, 0.45"/>
            <float name="roughness" value="0.8"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="metal">
        <point name="center" x="-1.15" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.95, 0.7, 0.3"/>
            <float name="metallic" value="1"/>
            <float name="roughness" value="0.35"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="glass">
        <point name="center" x="0" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.9, 0.95, 1"/>
            <float name="spec_trans" value="1"/>
            <float name="roughness" value="0.3"/>
            <float name="eta" value="1.5"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="coated">
        <point name="center" x="1.15" y="0.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.2, 0.4, 0.8"/>
            <float name="metallic" value="0.2"/>
            <float name="roughness" value="0.5"/>
            <float name="specular" value="0.6"/>
            <float name="spec_tint" value="0.5"/>
            <float name="anisotropic" value="0.4"/>
            <float name="clearcoat" value="1"/>
            <float name="clearcoat_gloss" value="0.7"/>
        </bsdf>
    </shape>
    <emitter type="envmap" id="sky">
        <string name="filename" value="sky-sun.exr"/>
        <transform name="to_world"><rotate y="1" angle="30"/></transform>
    </emitter>
</scene>
